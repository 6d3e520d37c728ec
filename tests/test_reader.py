"""What a reader sees: numbers by magnitude, the command line's hints and help, the report at a glance."""
from __future__ import annotations

import math

import numpy as np
import pytest

from acs.tables import Column, Table, format_number, format_percent, number_formatter


def test_a_column_prints_one_fixed_point_format_by_magnitude() -> None:
    # the Kp column of hw6 on the RRR arm: 4 significant digits for the smallest, the same decimals for all
    f = number_formatter([3068.9, 2031.48, 598.709])
    assert [f(x) for x in (3068.9, 2031.48, 598.709)] == ["3068.9", "2031.5", "598.7"]
    # no scientific notation between 1e-3 and 1e4; scientific outside it, 4 significant digits
    assert format_number(0.0012345) == "0.001234" and format_number(9999.4) == "9999"
    assert format_number(1.2345e-5) == "1.234e-05" and format_number(123456.0) == "123456"
    assert format_number(123456.7) == "1.235e+05"


def test_round_off_below_1e_12_of_the_column_prints_as_zero() -> None:
    # theory's offset of J1 (1.02e-33) beside 0.154 rad is round-off: 0, not 1.01905e-33
    f = number_formatter([1.01905e-33, 0.154363, 0.243704])
    assert f(1.01905e-33) == "0" and f(0.154363) == "0.1544"
    assert f(-0.0) == "0" and f(-2e-14) == "0"
    # a small number that is not round-off of its column keeps its sign and exponent
    g = number_formatter([-1.12133e-14, 2.76e-14])
    assert g(-1.12133e-14) == "-1.121e-14"
    # the largest number of a fixed-point column shows at most 4 + 3 significant digits
    h = number_formatter([-0.0012, 5000.0])
    assert h(-0.0012) == "-0.001" and h(5000.0) == "5000.000"


def test_whole_numbers_print_as_integers_and_percentages_to_three_digits() -> None:
    assert format_number(4.0) == "4" and format_number(np.int64(29)) == "29"
    assert number_formatter([4.0, 12.0])(4.0) == "4"
    assert format_percent(100.0) == "100 %" and format_percent(-0.0412345) == "-0.0412 %"
    assert format_percent(12.345) == "12.3 %" and format_percent(0.0) == "0 %" and format_percent(None) == "—"
    assert format_number(math.nan) == "—" and format_number(-math.inf) == "-inf" and format_number(None) == "—"


def test_table_columns_are_formatted_by_magnitude_unless_given_a_format() -> None:
    t = Table([Column("joint", ["J1", "J2"]), Column("Kp", [3068.9, 598.709], unit="N m/rad"),
               Column("e", [1.0e-33, 0.154363], unit="rad"), Column("x", [1.0, 2.0], fmt="{:.2f}")])
    rows = [ln.split() for ln in t.text().splitlines()[2:]]
    assert rows == [["J1", "3068.9", "0", "1.00"], ["J2", "598.7", "0.1544", "2.00"]]


@pytest.mark.parametrize("values", [[1e-3, 2e-3], [0.5, 9999.0], [1.5, 2.25, 3.125]])
def test_fixed_point_between_1e_3_and_1e4_has_no_exponent(values) -> None:
    f = number_formatter(values)
    for v in values:
        s = f(v)
        assert "e" not in s and float(s) == pytest.approx(v, rel=5e-4)


# ------------------------------------------------------------------------------ the command line


def _cli(capsys, *argv: str) -> tuple[int, str, str]:
    from acs import cli

    try:
        code = cli.main(list(argv))
    except SystemExit as exc:  # argparse's usage errors and --help go through parser.exit
        code = int(exc.code or 0)
    cap = capsys.readouterr()
    return code, cap.out, cap.err


@pytest.mark.parametrize("argv, hint", [
    (["hw66"], "invalid choice: 'hw66' (did you mean 'hw6'?)"),
    (["hw6", "--quik"], "unrecognized arguments: --quik (did you mean '--quick'?)"),
    (["hw1", "--robot", "rrx"], "unknown robot 'rrx' (did you mean 'rrr' or 'rpr'?)"),
    (["report", "--only", "hw06"], "unknown homework 'hw06' (did you mean"),
])
def test_a_misspelt_name_gets_the_closest_ones(capsys, argv, hint) -> None:
    code, out, err = _cli(capsys, *argv)
    lines = err.strip().splitlines()
    assert code == 2 and len(lines) == 1 and lines[0].startswith("acs: error: ") and hint in lines[0], err
    assert out == ""  # no header for a run that does not start


def test_no_suggestion_when_nothing_is_close(capsys) -> None:
    code, _, err = _cli(capsys, "hw1", "--robot", "zzzzzz")
    assert code == 2 and "did you mean" not in err and "known: " in err


def test_robot_names_are_case_insensitive(capsys) -> None:
    import acs

    assert acs.load("RRR").name == "rrr" and acs.load("Irb1600").name == "irb1600"
    code, out, _ = _cli(capsys, "hw1", "--robot", "RPR", "--json", "--no-plots")
    assert code == 0 and json_of(out)["robot"] == "rpr"


def json_of(text: str) -> dict:
    import json

    return json.loads(text)


def test_every_homework_help_shows_its_default_robot_and_examples(capsys) -> None:
    from acs import experiments

    for name, exp in experiments.load_all().items():
        code, out, _ = _cli(capsys, name, "--help")
        robot = exp.default_robot or exp.robots[0]
        assert code == 0 and f"default robot: {robot}" in out and "examples:" in out, name
        assert f"  acs {name} " in out and f"out/{name}/{robot}" in out, name


def test_every_other_command_help_has_examples(capsys) -> None:
    for argv in (["--help"], ["list", "--help"], ["sweep", "--help"], ["linear", "--help"]):
        code, out, _ = _cli(capsys, *argv)
        assert code == 0 and ("examples:" in out or "example:" in out) and "\n  acs " in out, argv


def test_report_help_has_a_description_defaults_and_examples(capsys) -> None:
    code, out, _ = _cli(capsys, "report", "--help")
    assert code == 0 and "browsable HTML report" in out
    assert "(default out/report)" in out and "examples:" in out and "acs report --quick" in out


def test_the_header_comes_before_the_run(capsys, monkeypatch, tmp_path) -> None:
    from acs import experiments

    exp = experiments.get("hw1")
    seen: list[str] = []
    real = type(exp).run

    def spy(self, robot, opts=None):
        seen.append(capsys.readouterr().out)  # what was printed when the run started
        return real(self, robot, opts)

    monkeypatch.setattr(type(exp), "run", spy)
    code, out, _ = _cli(capsys, "hw1", "--robot", "rrr", "--no-plots")
    assert code == 0 and seen == [f"== hw1 (rrr): {exp.title}\n"]


class _Terminal:
    """A stream that says it is a terminal and keeps what is written to it."""

    def __init__(self, tty: bool = True) -> None:
        self.parts: list[str] = []
        self.tty = tty

    def isatty(self) -> bool:
        return self.tty

    def write(self, s: str) -> int:
        self.parts.append(s)
        return len(s)

    def flush(self) -> None:
        pass


def test_a_spinner_turns_on_a_terminal_only_and_clears_its_line() -> None:
    import threading

    from acs.cli import _Spinner

    term = _Terminal()
    three = threading.Event()
    with _Spinner("hw6 on rrr", stream=term, interval=0.01):
        for _ in range(500):  # until it has drawn three frames (at most 5 s)
            if len(term.parts) >= 3:
                three.set()
                break
            three.wait(0.01)
    assert three.is_set()
    frames = term.parts[:-1]
    assert all(p.startswith("\r") and "hw6 on rrr · " in p and p.endswith(" s") for p in frames)
    assert frames[0][1] != frames[1][1]  # it turns
    assert term.parts[-1] == "\r\033[K"  # the line is cleared at the end
    pipe = _Terminal(tty=False)
    with _Spinner("hw6 on rrr", stream=pipe, interval=0.01):
        threading.Event().wait(0.05)
    assert pipe.parts == []  # a pipe or a file gets nothing


def test_the_distribution_name_is_not_the_taken_acs_and_readme_installs_it() -> None:
    import re
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    pyproject = (root / "pyproject.toml").read_text(encoding="utf-8")  # tomllib is Python 3.11+: the two lines
    name = re.search(r'^\[project\]\nname = "([^"]+)"', pyproject, re.M)[1]
    assert name == "acs-manipulators"  # `acs` on PyPI is the Azure Container Service CLI (2016)
    assert re.search(r'^\[project\.scripts\]\nacs = "acs\.cli:main"$', pyproject, re.M)  # the command keeps its name
    readme = (root / "README.md").read_text(encoding="utf-8")
    assert f"pip install {name}" in readme and f"pip install '{name}[sweep]'" in readme


# ------------------------------------------------------------------------------ the report at a glance


def _record(**kw):
    from acs import experiments, report

    comps = [experiments.Comparison("e_J2 [rad]", 0.154363, 0.154, "", None),            # within 0.5 %
             experiments.Comparison("B11 [kg m²]", 1.0292, 1.05, "see docs/kinematics.md#dh", 1e-3),
             experiments.Comparison("law", "PD + g", "PD + g")]
    base = dict(name="zz", robot="rrr", title="a made-up homework", status="warning", seconds=1.0,
                comparisons=[report._comparison_dict(c) for c in comps],
                warnings=[f"warning {i}" for i in range(29)], pages=["zz/rrr/pd_gravity_qd.html", "zz/rrr/pd.html"])
    base.update(kw)
    return report.RunRecord(**base)


def test_comparisons_carry_a_status_mark_and_word_and_their_tolerance() -> None:
    import re

    from acs import report

    page = report._homework_page("zz", [_record()], ["zz"])
    table = page.split("<h3>acs against the report</h3>", 1)[1].split("</table>", 1)[0]
    heads = re.findall(r"<th>(.*?)</th>", table)
    assert heads == ["status", "quantity", "acs", "published", "deviation", "tolerance", "relative",
                     "reason where they differ"]
    rows = re.findall(r"<tr class=\"(\w*)\">(.*?)</tr>", table, re.S)
    cells = [[re.sub(r"<[^>]+>", "", c).strip() for c in re.findall(r"<td[^>]*>(.*?)</td>", r, re.S)] for _, r in rows]
    assert [cls for cls, _ in rows] == ["agrees", "differs", ""]
    assert [c[0] for c in cells] == ["✓ agrees", "✗ differs", "— not compared"]  # readable without the colour
    # 0.154363 − 0.154 = 3.63e-4 is within 0.5 % of 0.154 (7.7e-4); 1.0292 − 1.05 = −0.0208 is beyond ± 0.001
    assert cells[0][2:7] == ["0.1544", "0.154", "3.630e-04", "± 0.5 % = 7.700e-04", "0.236 %"]
    assert cells[1][2:7] == ["1.029", "1.05", "-0.02080", "± 0.001000", "-1.98 %"]
    # acs's value shows at least the digits the report printed (-29.77 beside -29.7672 would look like a miss)
    assert report.printed_digits(-29.7672) == 6 and report.printed_digits(0.154) == 3 and report.printed_digits(0) == 0
    from acs import experiments

    one = experiments.Comparison("a3 J1", -29.76718, -29.7672, "", 1e-3)
    page2 = report._homework_page("zz", [_record(comparisons=[report._comparison_dict(one)])], ["zz"])
    assert ">-29.7672</td>" in page2 and ">-29.77</td>" not in page2
    assert cells[2][2:7] == ["PD + g", "PD + g", "—", "—", "—"]


def test_a_docs_page_named_in_a_reason_is_a_link() -> None:
    from acs import report

    page = report._homework_page("zz", [_record()], ["zz"])
    target = (report._docs_dir() / "kinematics.md").resolve().as_uri() + "#dh"
    assert f'<a href="{target}">docs/kinematics.md#dh</a>' in page
    assert str(report.links("docs/no_such_page.md & <b>")) == "docs/no_such_page.md &amp; &lt;b&gt;"  # escaped, no link


def test_warnings_fold_below_the_comparisons_and_the_status_is_amber() -> None:
    from acs import report

    rec = _record()
    page = report._homework_page("zz", [rec], ["zz"])
    table_at = page.index("<h3>acs against the report</h3>")
    fold = page.index('<details class="warnings"><summary class="warn">⚠ 29 warnings</summary>')
    assert table_at < fold < page.index("<li>warning 0</li>") and "<li>warning 0</li>" not in page[:table_at]
    assert '<span class="warn">⚠ ok, 29 warnings</span>' in page
    index = report._index_page({"zz": [rec]}, 1.0, True)
    assert '<span class="warn">⚠ ok, 29 warnings</span>' in index and '<span class="ok">' in index
    ok = report._index_page({"zz": [_record(warnings=[], status="ok")]}, 1.0, True)
    assert '<span class="ok">✓ ok</span>' in ok
    failed = report._index_page({"zz": [_record(warnings=[], status="failed", error="boom")]}, 1.0, True)
    assert '<span class="failed">✗ failed</span>' in failed


def test_animation_links_are_named_for_a_reader() -> None:
    from acs import report

    page = report._homework_page("zz", [_record()], ["zz"])
    assert '<a href="zz/rrr/pd_gravity_qd.html" title="pd_gravity_qd">PD + g(q_d), constant</a>' in page
    assert '<a href="zz/rrr/pd.html" title="pd">PD without gravity compensation</a>' in page
    assert report.case_name("rrr_pd_gravity") == "rrr: PD + g(q)"
    assert report.case_name("pd_alpha_0.1") == "PD α = 0.1"


# ------------------------------------------------------------------------------ the docs


def test_the_cli_reference_page_is_current() -> None:
    from pathlib import Path

    from acs.cli import REFERENCE_MARKER, reference_markdown

    page = (Path(__file__).resolve().parents[1] / "docs" / "cli.md").read_text(encoding="utf-8")
    head, generated = page.split(REFERENCE_MARKER + "\n", 1)
    assert generated == reference_markdown(), "run: python -m acs.cli --reference docs/cli.md"
    assert "## Exit codes and signals" in head and "| 130 |" in head and "| 143 |" in head
    for name in ("report", "sweep", "linear", "hw1", "hw14", "seed002_jsid"):
        assert f"\n## acs {name}\n" in generated and f"usage: acs {name}" in generated


def _doc_examples() -> list[tuple[str, str]]:
    """(page, arguments) of every ``acs …`` command in a shell block of README.md and docs/*.md."""
    import re
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    pages = [root / "README.md", *sorted((root / "docs").glob("*.md"))]
    out = []
    for page in pages:
        if page.name in ("cli.md", "results.md"):  # generated
            continue
        for block in re.findall(r"```(?:bash|sh|console)\n(.*?)```", page.read_text(encoding="utf-8"), re.S):
            for line in block.splitlines():
                for part in line.split("#")[0].split("&&"):
                    m = re.fullmatch(r"\s*(?:\S*/)?acs (.*?)\s*", part)
                    if m:
                        out.append((page.name, m[1]))
    return out


def test_the_docs_have_command_examples_to_check() -> None:
    examples = _doc_examples()
    assert len(examples) >= 15 and ("index.md", "hw3 --robot rrr") in examples
    assert any(page == "README.md" and args == "report" for page, args in examples)


@pytest.mark.slow  # runs every homework example of the docs (quick mode): about a minute
@pytest.mark.parametrize("page, args", _doc_examples(), ids=[f"{p}: acs {a}" for p, a in _doc_examples()])
def test_every_command_example_of_the_docs_runs(page, args, tmp_path, capsys) -> None:
    """Each example parses as written (an unknown command, flag or choice fails here). A homework
    example then runs as written plus ``--quick --out <tmp>`` (``--live``, which serves until
    Ctrl-C, as ``--animate``); a ``sweep`` example runs in process with 3 points a grid, 16 samples
    and a 0.5 s horizon; a ``report`` example runs as one quick homework (its whole run is
    tests/test_report.py's)."""
    import shlex

    from acs import cli, experiments

    argv = shlex.split(args)
    parser = cli.build_parser()
    try:
        parsed = parser.parse_args(argv)
    except SystemExit as exc:
        assert exc.code == 0 and "--help" in argv, f"{page}: acs {args} does not parse"
        return
    capsys.readouterr()
    out = str(tmp_path / "out")
    if parsed.command in experiments.load_all():
        run = [a if a != "--live" else "--animate" for a in argv] + ["--quick", "--out", out]
    elif parsed.command == "report":
        run = ["report", "--quick", "--no-animate", "--only", "hw1", "--out", out]  # --docs would rewrite docs/
    elif parsed.command == "sweep":
        run = _small_sweep([*argv, "--quick", "--workers", "0", "--no-plots", "--out", out])
    else:
        run = argv
    code = cli.main(run)
    err = capsys.readouterr().err
    assert code == 0, f"{page}: acs {args}: exit {code}\n{err}"


def _small_sweep(argv: list[str]) -> list[str]:
    """A sweep example with its grids at 3 points, at most 16 samples and a 0.5 s horizon (its flags otherwise)."""
    import re

    out: list[str] = []
    for a in argv:
        m = re.fullmatch(r"(\w+=[^:]+:[^:]+):\d+", a)
        if m:
            a = f"{m[1]}:3"
        elif out and out[-1] == "--samples":
            a = "16"
        elif out and out[-1] == "--t-final":
            a = "0.5"
        out.append(a)
    return out if "--t-final" in out else [*out, "--t-final", "0.5"]


def test_sweep_says_that_random_samples_draw_model_errors_only(capsys) -> None:
    code, out, _ = _cli(capsys, "sweep", "--help")
    flat = " ".join(out.split())
    assert code == 0 and "--samples with --mass-error: the only random draw" in flat
    code, _, err = _cli(capsys, "sweep", "hw6", "--samples", "200")
    assert code == 2 and len(err.strip().splitlines()) == 1
    assert "the samples draw model errors only: add --mass-error P% (e.g. --samples 200 --mass-error 10%)" in err


def test_docs_results_rows_carry_the_status_and_tolerance(tmp_path) -> None:
    from acs import report

    rec = _record(warnings=[], status="ok", pages=[])
    report.refresh_docs({"zz": [rec]}, tmp_path / "report", tmp_path / "docs", quick=True)
    text = (tmp_path / "docs" / "results.md").read_text(encoding="utf-8")
    assert "### zz on rrr (✓ ok)" in text
    assert "| status | quantity | acs | published | deviation | tolerance | reason |" in text
    assert "| ✓ agrees | e_J2 [rad] | 0.1544 | 0.154 | 3.630e-04 | ± 0.5 % = 7.700e-04 |  |" in text
    assert ("| ✗ differs | B11 [kg m²] | 1.029 | 1.05 | -0.02080 | ± 0.001000 | "
            "see [docs/kinematics.md#dh](kinematics.md#dh) |") in text
    assert "| — not compared | law | PD + g | PD + g | — | — |  |" in text


def _hooks():
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parents[1] / "scripts" / "mkdocs_hooks.py"
    spec = importlib.util.spec_from_file_location("acs_mkdocs_hooks", path)
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_katex_comes_from_a_pinned_package_and_a_tampered_one_is_refused(tmp_path, monkeypatch) -> None:
    import io
    import stat
    import tarfile

    hooks = _hooks()
    # a fake npm whose `npm pack` writes a katex tarball that is not the pinned one
    tgz = io.BytesIO()
    with tarfile.open(fileobj=tgz, mode="w:gz") as tar:
        data = b"alert('not katex')"
        info = tarfile.TarInfo("package/dist/katex.min.js")
        info.size = len(data)
        tar.addfile(info, io.BytesIO(data))
    (tmp_path / "fake.tgz").write_bytes(tgz.getvalue())
    npm = tmp_path / "npm"
    npm.write_text(f"#!/bin/sh\ncp {tmp_path / 'fake.tgz'} \"$5/katex-{hooks.KATEX_VERSION}.tgz\"\n")
    npm.chmod(npm.stat().st_mode | stat.S_IEXEC)
    monkeypatch.setattr(hooks.shutil, "which", lambda name: str(npm) if name == "npm" else None)
    with pytest.raises(hooks.KatexError, match="integrity sha512-.* is not the pinned"):
        hooks._fetch(tmp_path / "katex")
    assert not (tmp_path / "katex").exists()  # nothing of it is kept
    monkeypatch.setattr(hooks.shutil, "which", lambda name: None)
    with pytest.raises(hooks.KatexError, match="install npm .* or set ACS_KATEX_DIR"):
        hooks._fetch(tmp_path / "katex")


def test_a_given_katex_folder_is_checked_and_served_under_assets(tmp_path, monkeypatch) -> None:
    from pathlib import Path

    hooks = _hooks()
    monkeypatch.setenv("ACS_KATEX_DIR", str(tmp_path))
    with pytest.raises(hooks.KatexError, match="missing katex.min.js, katex.min.css, contrib/auto-render.min.js"):
        hooks.katex_dir()
    for rel in (*hooks.KATEX_FILES, "fonts/KaTeX_Main-Regular.woff2"):
        (tmp_path / rel).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / rel).write_text("x")
    assert hooks.katex_dir() == tmp_path
    assert hooks.katex_files(tmp_path) == [*hooks.KATEX_FILES, "fonts/KaTeX_Main-Regular.woff2"]
    from mkdocs.config import load_config
    from mkdocs.structure.files import Files

    (tmp_path / "docs").mkdir()
    hook = Path(__file__).resolve().parents[1] / "scripts" / "mkdocs_hooks.py"
    (tmp_path / "mkdocs.yml").write_text(f"site_name: t\nhooks:\n  - {hook}\n")
    config = load_config(str(tmp_path / "mkdocs.yml"))  # mkdocs runs the hooks as it does in a build
    config = config.plugins.on_config(config)
    files = config.plugins.on_files(Files([]), config=config)
    assert sorted(f.src_uri for f in files) == sorted(f"assets/katex/{r}" for r in hooks.katex_files(tmp_path))
    assert all(f.abs_src_path.startswith(str(tmp_path)) for f in files)


def test_the_site_loads_math_from_itself_and_the_laws_are_display_math() -> None:
    import re
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    conf = (root / "mkdocs.yml").read_text(encoding="utf-8")
    assert "pymdownx.arithmatex" in conf and "hooks:\n  - scripts/mkdocs_hooks.py" in conf
    assets = re.findall(r"^  - (\S+\.(?:js|css))$", conf, re.M)
    assert assets and all(not a.startswith(("http:", "https:", "//")) for a in assets)  # no CDN
    laws = (root / "docs" / "joint_control.md").read_text(encoding="utf-8").split("## The laws", 1)[1]
    laws = laws.split("\n## ", 1)[0]
    assert laws.count("$$") >= 24 and "$$\\tau = K_p e + K_d \\dot e + g(q)$$" in laws


@pytest.mark.slow  # two quick joint-space runs on the RPR arm, ~20 s
@pytest.mark.parametrize("name", ["hw6", "hw7"])
def test_every_column_head_of_the_joint_space_tables_has_its_unit(name) -> None:
    import re

    from acs import experiments

    out = experiments.get(name).run("rpr", experiments.Options(quick=True, plots=False))
    lines = out.text.splitlines()
    heads = [lines[i - 1] for i, ln in enumerate(lines) if i and re.fullmatch(r"-+( +-+)+", ln)]
    assert len(heads) >= 3
    for head in heads:
        cells = re.split(r"  +", head.strip())
        assert all(re.search(r"\[[^\]]+\]$", c) for c in cells[1:]), head  # after "joint" (or ωn's own)
    if name == "hw7":  # RPR: J2 is prismatic, its torque is a force
        assert "max|τ1| [N m]  max|τ2| [N]  max|τ3| [N m]" in out.text
    else:
        assert "Kp [N m/rad | N/m]" in out.text and "RMS dtau [N m | N]" in out.text
