"""Every invalid netlist gets one clear error, from the library and from ``e2h-simulate``.

The corpus is ``tests/invalid/`` (its README gives the format of the expectations). Each
file must give a :class:`NetlistError` whose issues carry the expected stable codes, each
naming the file, the line and the culprit; the command line must print that as one message,
without a traceback, exit with status 2 and write nothing. (The codes are what is compared,
not the words, so that a message can be improved without touching the corpus.) Then random
garbage and random mutations of valid netlists are thrown at the library: nothing but a
NetlistError may come out.
"""
from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
import traceback
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import e2h_netlist as e2h

ROOT = Path(__file__).resolve().parent.parent
CORPUS = ROOT / "tests" / "invalid"
MARKER = "# <-"


@dataclass
class Case:
    path: Path
    codes: list[str] = field(default_factory=list)
    culprits: list[str | None] = field(default_factory=list)
    lines: list[int] = field(default_factory=list)
    t_end: float | None = None
    overrides: dict[str, float] = field(default_factory=dict)

    @property
    def name(self):
        return self.path.stem


def read_case(path: Path) -> Case:
    case = Case(path)
    marked, given_lines = [], None
    for number, text in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
        if text.rstrip().endswith(MARKER):
            marked.append(number)
        m = re.match(r"#\s*(code|culprit|line|t-end|set):\s*(.*?)\s*$", text)
        if not m:
            continue
        key, value = m.groups()
        if key == "code":
            case.codes = value.split()
        elif key == "culprit":
            case.culprits = [None if v == "-" else v for v in value.split()]
        elif key == "line":
            given_lines = [int(v) for v in value.split()]
        elif key == "t-end":
            case.t_end = float(value)
        elif key == "set":
            name, _, number_text = value.partition("=")
            case.overrides[name.strip()] = float(number_text)
    case.lines = given_lines if given_lines is not None else marked
    return case


CASES = [read_case(p) for p in sorted(CORPUS.glob("*.yaml"))]


def test_the_corpus_is_large_and_well_formed():
    assert len(CASES) >= 40
    for case in CASES:
        assert case.codes, f"{case.path.name}: no '# code:' line"
        assert case.culprits, f"{case.path.name}: no '# culprit:' line"
        assert len(case.codes) == len(case.culprits), \
            f"{case.path.name}: {len(case.codes)} codes for {len(case.culprits)} culprits"
        assert len(case.lines) == len(case.culprits), \
            f"{case.path.name}: {len(case.lines)} lines marked for {len(case.culprits)} culprits"


def check_issues(case: Case, issues) -> None:
    """One issue per expected problem: its code, its culprit and its line."""
    assert Counter((i.element, i.code) for i in issues) == \
        Counter(zip(case.culprits, case.codes)), f"{case.path.name}: {issues}"
    assert Counter(i.line for i in issues) == Counter(case.lines)


def check_message(case: Case, message: str):
    """The place (FILE:LINE:) and the culprit of every expected problem, as a reader sees
    them."""
    for line in case.lines:
        assert f"{case.path}:{line}:" in message, \
            f"{case.path.name}: line {line} not in:\n{message}"
    for culprit in case.culprits:
        if culprit is not None:
            assert f"'{culprit}'" in message, f"{case.path.name}: {culprit!r} not in:\n{message}"


def run_library(case: Case):
    """load + compile must refuse the netlist, or, with a t-end, the run must fail."""
    stage = "load"
    net = e2h.load(str(case.path))
    stage = "compile"
    model = e2h.compile(net)
    if case.t_end is None:
        pytest.fail(f"{case.path.name}: load and compile accepted an invalid netlist")
    stage = "simulate"
    model.simulate(t_end=case.t_end, params=case.overrides or None)
    pytest.fail(f"{case.path.name}: the run to t = {case.t_end} raised nothing ({stage})")


@pytest.mark.parametrize("case", CASES, ids=[c.name for c in CASES])
def test_library_refuses_with_the_place_and_the_culprit(case, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("E2H_CACHE_DIR", str(tmp_path / "cache"))
    start = time.perf_counter()
    with pytest.raises(e2h.NetlistError) as info:
        run_library(case)
    elapsed = time.perf_counter() - start
    exc = info.value
    check_issues(case, exc.issues)
    check_message(case, str(exc))
    assert all(i.file == str(case.path) for i in exc.issues)
    # the attributes are those of the first problem
    first = exc.issues[0]
    assert (exc.file, exc.line, exc.element, exc.field) == \
        (first.file, first.line, first.element, first.field)
    assert elapsed < 20, f"{case.path.name}: {elapsed:.1f} s to refuse"
    assert [p.name for p in tmp_path.iterdir() if p.name != "cache"] == [], "files were written"


RUN_CASES = [c for c in CASES if c.t_end is not None]


@pytest.fixture(scope="module")
def c_cache(tmp_path_factory):
    """One cache for the C libraries of this module, so each is built once."""
    saved = os.environ.get("E2H_CACHE_DIR")
    os.environ["E2H_CACHE_DIR"] = str(tmp_path_factory.mktemp("c-cache"))
    yield
    if saved is None:
        del os.environ["E2H_CACHE_DIR"]
    else:
        os.environ["E2H_CACHE_DIR"] = saved


@pytest.mark.parametrize("case", RUN_CASES, ids=[c.name for c in RUN_CASES])
def test_runs_fail_alike_with_the_c_backend(case, c_cache):
    """The C backend computes NaN where the numpy one raises: the diagnosis is the same."""
    model = e2h.compile(str(case.path), backend="c")
    if model.backend != "c":
        pytest.skip("the C backend cannot build here")
    with pytest.raises(e2h.NetlistError) as info:
        model.simulate(t_end=case.t_end, params=case.overrides or None)
    check_issues(case, info.value.issues)
    check_message(case, str(info.value))


def simulate_command() -> list[str]:
    found = shutil.which("e2h-simulate")
    if found:
        return [found]
    return [sys.executable, "-c", "import sys; from e2h_netlist.cli import simulate_main; "
                                  "sys.exit(simulate_main())"]


def cli_args(case: Case) -> list[str]:
    args = [str(case.path), "--t-end", str(case.t_end or 1.0), "-o", "out.csv"]
    for name, value in case.overrides.items():
        args += ["--set", f"{name}={value}"]
    return args


def run_forked(argv: list[str], cwd: Path) -> tuple[int, str, str]:
    """e2h-simulate's entry point in a child process forked from this one: its exit status,
    stdout and stderr, as a fresh process would give them, without paying the imports."""
    out, err = tempfile.TemporaryFile(), tempfile.TemporaryFile()
    pid = os.fork()
    if pid == 0:  # the child: never returns into pytest
        code = 99
        try:
            os.chdir(cwd)
            os.dup2(out.fileno(), 1)
            os.dup2(err.fileno(), 2)
            sys.stdout = open(1, "w", closefd=False)  # noqa: SIM115
            sys.stderr = open(2, "w", closefd=False)  # noqa: SIM115
            from e2h_netlist.cli import simulate_main
            code = simulate_main(argv)
        except SystemExit as exc:
            code = exc.code if isinstance(exc.code, int) else 1
        except BaseException:  # noqa: BLE001 - shown as the traceback the test looks for
            traceback.print_exc()
        finally:
            sys.stdout.flush()
            sys.stderr.flush()
            os._exit(code)
    _, status = os.waitpid(pid, 0)
    out.seek(0), err.seek(0)
    return os.waitstatus_to_exitcode(status), out.read().decode(), err.read().decode()


@pytest.mark.parametrize("case", CASES, ids=[c.name for c in CASES])
def test_command_line_prints_one_message_and_exits_2(case, tmp_path, monkeypatch):
    monkeypatch.setenv("E2H_CACHE_DIR", str(tmp_path / "cache"))
    monkeypatch.delenv("E2H_TRACEBACK", raising=False)
    work = tmp_path / "work"
    work.mkdir()
    code, stdout, stderr = run_forked(cli_args(case), work)
    check_command_output(case, code, stdout, stderr, work)


def check_command_output(case, code, stdout, stderr, work):
    assert code == 2, f"{case.path.name}: exit {code}\n{stderr}"
    assert "Traceback" not in stderr
    assert "internal error" not in stderr
    assert stdout == ""
    lines = stderr.strip().splitlines()
    assert lines[0].startswith("error: ")
    assert len(lines) == len(case.culprits), stderr  # one line per problem, nothing else
    check_message(case, stderr)
    written = sorted(p.name for p in work.iterdir())
    assert written == [], f"{case.path.name}: wrote {written}"


# the installed command itself, as a user runs it: one file of each stage
COMMAND_CASES = ["yaml_python_tag", "hostile_import", "several_problems", "pressure_source_loop",
                 "run_chamber_empties", "run_override_negative"]


@pytest.mark.parametrize("name", COMMAND_CASES)
def test_installed_command(name, tmp_path):
    case = next(c for c in CASES if c.name == name)
    env = dict(os.environ, E2H_CACHE_DIR=str(tmp_path / "cache"))
    env.pop("E2H_TRACEBACK", None)
    work = tmp_path / "work"
    work.mkdir()
    proc = subprocess.run(simulate_command() + cli_args(case), cwd=work, env=env,
                          capture_output=True, text=True, timeout=300)
    check_command_output(case, proc.returncode, proc.stdout, proc.stderr, work)


def test_command_line_refuses_a_missing_file(tmp_path):
    proc = subprocess.run(simulate_command() + ["no_such_netlist", "--t-end", "1"],
                          cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    assert "no such netlist file" in proc.stderr and "Traceback" not in proc.stderr


# --- garbage ------------------------------------------------------------------------

VALID = [(ROOT / "circuits" / f"{n}.yaml").read_text()
         for n in ("windkessel3", "rc_ladder", "closed_loop_heart")]
SOURCES = VALID + [c.path.read_text() for c in CASES if len(c.path.read_text()) < 2000]
TOKENS = ["R", "C", "-1", "0", "1e309", "nan", "inf", "[", "]", "{", "}", ":", ",", "'", '"',
          "&a ", "*a", "!!python/object/apply:os.system ", "P(p)", "P(ground)", "P(nowhere)",
          "t", "where(", "**", "9**9**9", "null", "~", "yes", "no", "- ", "\t", "  ", "\n",
          "type", "nodes", "resistor", "capacitor", "valve", "chamber", "inductor",
          "pressure_source", "flow_source", "table", "periodic", "ground", "in", "p", "x",
          "1.5", "2020-01-01", "2020-13-45", "0x1F", "1:30", "%", "|", ">", "#", "E", "I", "Q",
          "lambda", "__x", "_", "é", "\ufeff", "abs(", "max(", ")", "min(", "1/0", "R_closed",
          "p0", "v0", "L", "period", "elements", "parameters", "signals", "<<: ", "---\n"]


def failure(text: str, t_end: float = 0.2) -> str | None:
    """What went wrong with this text, if it was anything but a NetlistError."""
    try:
        model = e2h.compile(e2h.load(text))
        model.simulate(t_end=t_end)
    except e2h.NetlistError as exc:
        if not exc.issues or not all(str(i) for i in exc.issues):
            return f"a NetlistError without a message: {exc.issues!r}"
    except Exception as exc:  # noqa: BLE001 - exactly what must not happen
        return f"{type(exc).__name__}: {exc}"
    return None


@st.composite
def mutated(draw):
    text = draw(st.sampled_from(SOURCES))
    for _ in range(draw(st.integers(1, 4))):
        lines = text.split("\n")
        op = draw(st.sampled_from(["delete", "swap", "duplicate", "insert", "insert", "insert"]))
        i = draw(st.integers(0, len(lines) - 1))
        j = draw(st.integers(0, len(lines) - 1))
        if op == "delete" and len(lines) > 1:
            del lines[i]
        elif op == "swap":
            lines[i], lines[j] = lines[j], lines[i]
        elif op == "duplicate":
            lines.insert(i, lines[j])
        text = "\n".join(lines)
        if op == "insert":
            pos = draw(st.integers(0, len(text)))
            cut = draw(st.integers(0, 3))
            text = text[:pos] + draw(st.sampled_from(TOKENS)) + text[pos + cut:]
    return text


GARBAGE_SETTINGS = settings(max_examples=60, deadline=None, derandomize=True,
                            suppress_health_check=[HealthCheck.too_slow])


@GARBAGE_SETTINGS
@given(mutated())
def test_mutated_netlists_give_netlist_errors_only(text):
    assert failure(text) is None, text


names = st.sampled_from(["name", "elements", "parameters", "signals", "ground", "period",
                         "type", "nodes", "R", "C", "L", "E", "v0", "p0", "Q", "P", "table",
                         "t", "value", "periodic", "x", "ground", "R_closed", "variants"])
scalars = st.one_of(st.none(), st.booleans(), st.integers(-10, 10),
                    st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=12),
                    st.sampled_from(["resistor", "capacitor", "chamber", "valve", "P(x)",
                                     "t % 1", "where(t < 1, 1, 2)", "abs(P(ground))"]))
documents = st.recursive(scalars, lambda inner: st.one_of(
    st.lists(inner, max_size=4), st.dictionaries(names, inner, max_size=5)), max_leaves=25)


@GARBAGE_SETTINGS
@given(documents)
def test_random_yaml_documents_give_netlist_errors_only(document):
    text = yaml.safe_dump(document)
    assert failure(text) is None, text


@pytest.mark.parametrize("text", ["", "\x00\x01", "name: [", "{", ":", "- - -", "? a\n: b",
                                  "name: x\nelements: !!set {a, b}", "\ufeffname: x",
                                  "name: x\n---\nname: y", "a: " + "[" * 5000])
def test_raw_garbage_gives_netlist_errors_only(text):
    assert failure(text) is None
