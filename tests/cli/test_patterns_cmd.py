"""`floorpilot patterns ...` run in-process on the sub-app with typer's CliRunner."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import pymupdf
import pytest
from typer.testing import CliRunner

from floorpilot.cli import patterns_cmd

runner = CliRunner()
MM_PER_PT = 25.4 / 72


def ink_fills(path: Path) -> set[tuple[int, ...]]:
    return {
        tuple(round(f * 255) for f in d["fill"])
        for page in pymupdf.open(path)
        for d in page.get_drawings()
        if d.get("fill") is not None and d["rect"].width * MM_PER_PT > 20
    }


def test_print_path_on_a3_is_one_page(tmp_path: Path) -> None:
    out = tmp_path / "red_path.pdf"
    result = runner.invoke(
        patterns_cmd.app,
        ["print", "--kind", "path", "--colour", "red", "--paper", "A3", "-o", str(out)],
    )
    assert result.exit_code == 0, result.output
    assert "1 sheet of A3" in result.stdout
    assert f"wrote {out}" in result.stdout
    assert "100 %" in result.stdout
    doc = pymupdf.open(out)
    assert doc.page_count == 1
    w_mm, h_mm = (doc[0].rect.width * MM_PER_PT, doc[0].rect.height * MM_PER_PT)
    assert sorted((w_mm, h_mm)) == [pytest.approx(297.0, abs=0.1), pytest.approx(420.0, abs=0.1)]
    assert ink_fills(out) == {(205, 35, 40)}


@pytest.mark.parametrize(
    ("kind", "paper", "pages"), [("home", "A3", 2), ("destination", "a3", 2), ("path", "A4", 3)]
)
def test_print_multi_sheet_pdf(tmp_path: Path, kind: str, paper: str, pages: int) -> None:
    out = tmp_path / f"{kind}.pdf"
    args = ["print", "-k", kind, "--paper", paper, "-o", str(out)]
    result = runner.invoke(patterns_cmd.app, args)
    assert result.exit_code == 0, result.output
    assert f"{pages} sheets of" in result.stdout
    assert "1 file:" in result.stdout
    assert "⊕" in result.stdout
    assert pymupdf.open(out).page_count == pages


def test_print_svg_from_the_suffix_writes_a_file_per_sheet(tmp_path: Path) -> None:
    out = tmp_path / "dest.svg"
    result = runner.invoke(patterns_cmd.app, ["print", "--kind", "destination", "-o", str(out)])
    assert result.exit_code == 0, result.output
    files = [tmp_path / "dest-1.svg", tmp_path / "dest-2.svg"]
    assert "2 sheets of A3" in result.stdout
    assert "2 files:" in result.stdout
    for f in files:
        assert f"wrote {f}" in result.stdout
        root = ET.parse(f).getroot()
        assert (root.get("width"), root.get("height")) == ("420mm", "297mm")
    assert not out.exists()


def test_format_option_adds_the_missing_suffix(tmp_path: Path) -> None:
    result = runner.invoke(
        patterns_cmd.app, ["print", "-o", str(tmp_path / "sheet"), "--format", "svg"]
    )
    assert result.exit_code == 0, result.output
    assert (tmp_path / "sheet.svg").exists()


def test_custom_colour_through_set_and_config(tmp_path: Path) -> None:
    out = tmp_path / "y.pdf"
    result = runner.invoke(
        patterns_cmd.app,
        [
            "print",
            "--colour",
            "yellow",
            "-o",
            str(out),
            "--set",
            "patterns.colours.yellow.ink_rgb=[230, 200, 30]",
        ],
    )
    assert result.exit_code == 0, result.output
    assert ink_fills(out) == {(230, 200, 30)}
    cfg = tmp_path / "c.yaml"
    cfg.write_text(
        "patterns:\n  colours:\n    orange:\n      ink_rgb: [240, 120, 20]\n      hue_deg: 25\n",
        encoding="utf-8",
    )
    out2 = tmp_path / "o.pdf"
    result = runner.invoke(
        patterns_cmd.app,
        ["print", "--colour", "orange", "-c", str(cfg), "-k", "home", "-o", str(out2)],
    )
    assert result.exit_code == 0, result.output
    assert ink_fills(out2) == {(240, 120, 20)}


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--kind", "ring"], "'ring' is not a pattern kind; allowed: path, home, destination"),
        (["--colour", "pink"], "'pink' is not configured; allowed: black, red, green, blue"),
        (["--paper", "B5"], "'B5' is not supported; allowed: A4, A3, A2, letter, tabloid"),
        (["--format", "png"], "'png' is not supported; allowed: pdf, svg"),
        (["--format", "svg"], "suffix .pdf does not match --format svg"),
        (["--set", "patterns.spacing_m=0.1"], "patterns.spacing_m"),
    ],
)
def test_bad_input_is_refused_with_one_line(tmp_path: Path, args: list[str], message: str) -> None:
    out = tmp_path / "x.pdf"
    result = runner.invoke(patterns_cmd.app, ["print", "-o", str(out), *args])
    assert result.exit_code == 2
    assert message in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1
    assert result.stderr.startswith("error:")
    assert not list(tmp_path.iterdir())


def test_unknown_suffix_without_format_is_refused(tmp_path: Path) -> None:
    result = runner.invoke(patterns_cmd.app, ["print", "-o", str(tmp_path / "x.png")])
    assert result.exit_code == 2
    assert "use .pdf or .svg or --format" in result.stderr


def test_layout_table_at_a_pose() -> None:
    result = runner.invoke(patterns_cmd.app, ["layout", "--kind", "home", "--pose", "1,2,90"])
    assert result.exit_code == 0, result.output
    rows = [line for line in result.stdout.splitlines() if line.strip().startswith("│")]
    assert len(rows) == 3
    cells = [[c.strip() for c in r.strip("│ ").split("│")] for r in rows]
    assert [c[:5] for c in cells] == [
        ["1", "small", "1.0000", "1.7500", "0.1000"],
        ["2", "large", "1.0000", "2.0000", "0.2000"],
        ["3", "small", "1.0000", "2.2500", "0.1000"],
    ]
    assert "reference" in cells[1][5]


def test_layout_negative_pose_and_bad_pose() -> None:
    result = runner.invoke(patterns_cmd.app, ["layout", "--pose=-1.5,0,0"])
    assert result.exit_code == 0, result.output
    assert "-1.7500" in result.stdout
    assert "-1.5000" in result.stdout
    bad = runner.invoke(patterns_cmd.app, ["layout", "--pose", "1,2"])
    assert bad.exit_code == 2
    assert "X,Y,HEADING_DEG" in bad.stderr
    bad = runner.invoke(patterns_cmd.app, ["layout", "--kind", "loop"])
    assert bad.exit_code == 2
    assert "allowed: path, home, destination" in bad.stderr


def test_help_lists_both_commands() -> None:
    result = runner.invoke(patterns_cmd.app, ["--help"])
    assert result.exit_code == 0
    assert "print" in result.stdout
    assert "layout" in result.stdout
