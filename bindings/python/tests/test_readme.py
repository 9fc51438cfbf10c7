"""The README's "Test your own warp from Python" example is examples/readme_example.py verbatim,
and it runs."""

import pathlib
import runpy

ROOT = pathlib.Path(__file__).resolve().parents[1]


def readme_block(readme=ROOT / "README.md"):
    text = readme.read_text()
    section = text.split("## Test your own warp from Python", 1)[1]
    return section.split("```python\n", 1)[1].split("```", 1)[0]


def test_readme_example_is_the_example_file():
    assert readme_block() == (ROOT / "examples" / "readme_example.py").read_text()


def test_the_main_readme_shows_the_same_example():
    top = ROOT.parents[1] / "README.md"
    assert readme_block(top) == (ROOT / "examples" / "readme_example.py").read_text()


def test_readme_example_runs(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    runpy.run_path(str(ROOT / "examples" / "readme_example.py"), run_name="__main__")
    assert (tmp_path / "disk_chi2.png").exists()
