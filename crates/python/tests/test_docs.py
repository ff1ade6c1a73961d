"""The examples in the package's docstrings run and print what they say."""

from __future__ import annotations

import doctest

import pivot
from conftest import REPO


def test_docstring_examples(monkeypatch):
    monkeypatch.chdir(REPO)
    globs = {"pivot": pivot}
    failed, tried = 0, 0
    parser, runner = doctest.DocTestParser(), doctest.DocTestRunner()
    for obj in (pivot.solve, pivot.Twin):
        test = parser.get_doctest(obj.__doc__, dict(globs), obj.__name__, None, 0)
        assert test.examples, f"{obj.__name__} has no example"
        result = runner.run(test)
        failed, tried = failed + result.failed, tried + result.attempted
    assert failed == 0 and tried >= 5


def test_the_readme_example_runs(monkeypatch, capsys):
    """README.md's Python example, as written, runs and prints its two lines."""
    monkeypatch.chdir(REPO)
    text = (REPO / "README.md").read_text()
    start = text.index("```python\n") + len("```python\n")
    code = text[start:text.index("```", start)]
    exec(compile(code, "README.md", "exec"), {})
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) == 2 and lines[0].startswith("True ")
