"""Provenance: the commit of cdpr's own source, never of a repository it merely sits in."""

import subprocess

from cdpr.provenance import source_commit


def git(*args, cwd):
    subprocess.run(
        ["git", "-c", "user.name=t", "-c", "user.email=t@t", *args],
        cwd=cwd,
        check=True,
        capture_output=True,
    )


def test_a_package_inside_someone_elses_repository_records_no_commit(tmp_path):
    git("init", "-q", cwd=tmp_path)
    (tmp_path / "README").write_text("the user's project")
    git("add", "README", cwd=tmp_path)
    git("commit", "-qm", "user", cwd=tmp_path)
    package = tmp_path / ".venv" / "site-packages" / "cdpr"
    package.mkdir(parents=True)
    (package / "__init__.py").write_text("")
    assert source_commit(package) is None


def test_a_tracked_source_tree_records_its_commit_and_dirty_state(tmp_path):
    package = tmp_path / "src" / "cdpr"
    package.mkdir(parents=True)
    (package / "__init__.py").write_text("")
    git("init", "-q", cwd=tmp_path)
    git("add", ".", cwd=tmp_path)
    git("commit", "-qm", "cdpr", cwd=tmp_path)
    head = subprocess.run(
        ["git", "rev-parse", "HEAD"], cwd=tmp_path, capture_output=True, text=True
    ).stdout.strip()
    assert source_commit(package) == head
    (package / "__init__.py").write_text("x = 1\n")
    assert source_commit(package) == head + "+dirty"
