"""The paper reproduction: ``plan`` (the runs, and running them), ``findings`` (the paper's
statements against our numbers), ``figures`` (the paper's figures), ``report`` (Markdown,
HTML, JSON)."""

from .findings import Finding, findings
from .plan import Reproduction, Settings, plan, reproduce

__all__ = ["Finding", "Reproduction", "Settings", "findings", "plan", "reproduce"]
