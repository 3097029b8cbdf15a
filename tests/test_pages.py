"""The per-paper pages (`experiments/<robot>/README.md`): one per robot, linked from the
top README; every figure or clip a page links exists; each page names the commands that
regenerate it, and those commands parse as the command lines would take them."""
import pathlib
import re
import shlex

import pytest

from mjxbal import robots

ROOT = pathlib.Path(__file__).resolve().parents[1]
PAGES = {p.parent.name: p for p in sorted((ROOT / "experiments").glob("*/README.md"))}
LINK = re.compile(r"\]\(([^)#\s]+)\)")


def commands(text: str) -> list[list[str]]:
    """The `python -m mjxbal.<cli> ...` lines of the page's bash blocks."""
    found = []
    for block in re.findall(r"```bash\n(.*?)```", text, re.S):
        for line in block.splitlines():
            words = shlex.split(line.split("#")[0])
            if words[:2] == ["python", "-m"] and words[2].startswith("mjxbal."):
                found.append(words[2:])
    return found


def test_every_robot_has_a_page_linked_from_the_readme():
    assert set(PAGES) == set(robots.names())
    readme = (ROOT / "README.md").read_text()
    for name in PAGES:
        assert f"experiments/{name}/README.md" in readme, name


@pytest.mark.parametrize("robot", sorted(PAGES))
def test_the_page_links_only_files_that_exist(robot):
    page = PAGES[robot]
    links = [x for x in LINK.findall(page.read_text()) if not x.startswith("http")]
    assert any(x.endswith((".png", ".gif")) for x in links), "a page shows its figures"
    assert any(x.endswith((".gif", ".mp4")) for x in links), "a page shows a clip"
    missing = [x for x in links if not (page.parent / x).exists()]
    assert not missing, missing


@pytest.mark.parametrize("robot", sorted(PAGES))
def test_the_page_names_commands_that_parse(robot, tmp_path):
    found = commands(PAGES[robot].read_text())
    assert found, "the page names the command that regenerates it"
    for cli, *argv in found:
        if cli == "mjxbal.sweep":
            from mjxbal.sweep.cli import checked
            checked(argv + ["--out", str(tmp_path)])
        elif cli == "mjxbal.experiments":
            from mjxbal.experiments.cli import checked
            checked(argv + ["--out", str(tmp_path)])
        elif cli == "mjxbal.render":
            from mjxbal.render.cli import parser
            parser().parse_args(argv)
        else:
            raise AssertionError(f"unknown command line {cli}")
