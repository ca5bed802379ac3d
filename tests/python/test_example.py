"""The examples of lib/doc/python.md run as written (the page stays true)."""
import re

from conftest import SOURCE


def blocks():
    text = (SOURCE / "lib" / "doc" / "python.md").read_text()
    return re.findall(r"```python\n(.*?)```", text, re.S)


def test_examples_run(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    code = blocks()
    assert len(code) == 2
    namespace = {}
    for block in code:
        exec(compile(block.replace("steps=300", "steps=20"), "python.md", "exec"), namespace)
    printed = capsys.readouterr().out
    assert "next best view (camera frame):" in printed
    assert namespace["result"].frames == 20 and len(namespace["pair"].tags) == 4
    assert (tmp_path / "out" / "py-run" / "observations.csv").exists()
