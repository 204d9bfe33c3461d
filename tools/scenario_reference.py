"""Print the scenario key reference, docs/scenario.md, from the schema.

    python tools/scenario_reference.py > docs/scenario.md

tests/test_scenario_reference.py fails when the file differs from what this prints.
"""

import argparse
import sys

from cdpr.scenario.reference import markdown

if __name__ == "__main__":
    argparse.ArgumentParser(description=__doc__.splitlines()[0]).parse_args()
    sys.stdout.write(markdown())
