"""The user docs stay in step with the code: every feature and profile key documented with a working
example, every relative link resolving, every table well formed, every body configuration parsing, and
the placement figure matching the default body configuration, its boards drawn as their mounts say."""

import re
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from bodypad.core.feature_catalog import FEATURES
from bodypad.core.frames import Mount
from bodypad.files.body_config import DEFAULT_BODY
from bodypad.rules import profile_from_text, validate_files
from bodypad.rules import schema as S

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
PROFILES_MD = DOCS / "profiles.md"
MARKDOWN = sorted(DOCS.glob("*.md")) + [ROOT / "README.md"]
SVG_NS = "{http://www.w3.org/2000/svg}"


def _text(path: Path) -> str:
    return path.read_text(encoding="utf-8")


def _without_code_blocks(text: str) -> str:
    """The text with fenced code blocks blanked out (their lines kept, so line numbers stay right)."""
    return re.sub(r"^[ \t]*```.*?^[ \t]*```", lambda m: "\n" * m.group(0).count("\n"), text, flags=re.M | re.S)


def _cells(row: str) -> list[str]:
    """Cells of a Markdown table row; a `|` inside a code span or escaped as `\\|` does not split."""
    cells, cell, i, tick_run = [], "", 0, 0
    body = row.strip()
    if body.startswith("|"):
        body = body[1:]
    if body.endswith("|") and not body.endswith("\\|"):
        body = body[:-1]
    while i < len(body):
        ch = body[i]
        if ch == "`":
            j = i
            while j < len(body) and body[j] == "`":
                j += 1
            run = j - i
            tick_run = 0 if tick_run == run else (run if tick_run == 0 else tick_run)
            cell += body[i:j]
            i = j
            continue
        if ch == "\\" and i + 1 < len(body) and body[i + 1] == "|":
            cell += "|"
            i += 2
            continue
        if ch == "|" and tick_run == 0:
            cells.append(cell.strip())
            cell = ""
        else:
            cell += ch
        i += 1
    cells.append(cell.strip())
    return cells


def _slug(heading: str) -> str:
    """GitHub's anchor for a heading: lower case, punctuation dropped, spaces to hyphens."""
    text = re.sub(r"[`*_]", "", heading.strip().lower())
    text = re.sub(r"[^\w\- ]", "", text)
    return text.replace(" ", "-")


def _anchors(path: Path) -> set[str]:
    prose = _without_code_blocks(_text(path))
    return {_slug(m.group(1)) for m in re.finditer(r"^#{1,6} (.+)$", prose, flags=re.M)}


def _feature_rows() -> dict[str, list[str]]:
    """Feature name -> the cells of its row in the feature reference table of docs/profiles.md."""
    rows = {}
    for line in _without_code_blocks(_text(PROFILES_MD)).splitlines():
        m = re.match(r"^\| `([a-z_]+\.[a-z_]+)` \|", line)
        if m and m.group(1) in FEATURES:
            rows[m.group(1)] = _cells(line)
    return rows


# --- profiles.md: every feature and every schema key --------------------------------------------------

def test_every_feature_of_the_catalogue_is_in_profiles_md():
    docs = _text(PROFILES_MD)
    missing = [name for name in FEATURES if f"`{name}`" not in docs]
    assert not missing, f"features not documented in docs/profiles.md: {missing}"


def test_every_key_of_the_rule_schema_is_in_profiles_md():
    docs = _text(PROFILES_MD)
    missing = [f"{table}.{key}" for table, keys in S.ALL_TABLES.items() for key in keys if f"`{key}`" not in docs]
    assert not missing, f"schema keys not documented in docs/profiles.md: {missing}"


@pytest.mark.parametrize("name", list(FEATURES))
def test_every_feature_has_a_valid_example_rule(name):
    rows = _feature_rows()
    assert name in rows, f"{name} has no row in the feature reference table of docs/profiles.md"
    cells = rows[name]
    example = re.fullmatch(r"`(\{.+\})`", cells[-1])
    assert example, f"the last cell of the {name} row is not an example rule in a code span: {cells[-1]!r}"
    text = f"bodypad_profile: 1\nrules:\n  - {example.group(1)}\n"
    profile = profile_from_text(text, f"docs/profiles.md ({name})")  # raises ProfileError when invalid
    assert profile.warnings == ()
    assert re.search(rf"feature: {re.escape(name)}[,}}]", example.group(1)), f"the {name} example reads another feature"
    spec = FEATURES[name]
    assert cells[1].split(",")[0].strip() == spec.kind, f"{name}: documented kind {cells[1]!r}, catalogue {spec.kind}"
    if spec.unit:
        assert spec.unit in cells[1], f"{name}: unit {spec.unit} missing from {cells[1]!r}"


def test_full_profiles_in_profiles_md_pass_bodypad_validate(tmp_path):
    blocks = re.findall(r"^```yaml\n(.*?)^```", _text(PROFILES_MD), flags=re.M | re.S)
    full = [b for b in blocks if b.startswith(f"{S.VERSION_KEY}:")]
    assert len(full) >= 10, f"expected the profile examples of docs/profiles.md, found {len(full)}"
    paths = []
    for i, block in enumerate(full):
        path = tmp_path / f"example_{i}.yaml"
        path.write_text(block, encoding="utf-8")
        paths.append(path)
    ok, lines = validate_files(paths)
    assert ok, "\n".join(lines)
    assert not [line for line in lines if "warning" in line], "\n".join(lines)
    assert len([line for line in lines if ": valid (" in line]) == len(full)


def test_the_learned_gesture_example_validates_beside_a_real_model(tmp_path):
    import numpy as np

    from bodypad.learned.gestures import FEATURE_JOINTS, GestureModel

    section = _text(PROFILES_MD).split("## Learned gestures", 1)[1].split("\n## ", 1)[0]
    example = next(b for b in re.findall(r"^```\n(.*?)^```", section, flags=re.M | re.S) if "gestures:" in b)
    name, model_file = re.search(r"^gestures:\n  (\w+): (\S+)$", example, flags=re.M).groups()
    rng = np.random.default_rng(0)
    model = GestureModel()
    for _ in range(3):
        model.add_example(name, rng.normal(size=(12, 3 * len(FEATURE_JOINTS))))
    model.fit().save(tmp_path / model_file)
    (tmp_path / "waving.yaml").write_text(example, encoding="utf-8")
    ok, lines = validate_files([tmp_path / "waving.yaml"])
    assert ok and not [line for line in lines if "warning" in line], "\n".join(lines)
    (tmp_path / model_file).unlink()
    ok, lines = validate_files([tmp_path / "waving.yaml"])
    assert not ok and "no such file" in "\n".join(lines)


# --- links and tables in docs/*.md and README.md -----------------------------------------------------

def _links(path: Path) -> list[tuple[int, str]]:
    prose = _without_code_blocks(_text(path))
    out = []
    for lineno, line in enumerate(prose.splitlines(), 1):
        line = re.sub(r"``.*?``|`[^`]*`", "", line)  # link syntax inside code spans is not a link
        out += [(lineno, m.group(1)) for m in re.finditer(r"\]\(([^)\s]+)(?:\s+\"[^\"]*\")?\)", line)]
    return out


def test_docs_have_links_to_check():
    assert sum(len(_links(p)) for p in MARKDOWN) >= 20


@pytest.mark.parametrize("path", MARKDOWN, ids=lambda p: p.name)
def test_every_relative_link_points_to_an_existing_file(path):
    broken = []
    for lineno, target in _links(path):
        if re.match(r"^[a-z][a-z0-9+.-]*:", target):  # http:, https:, mailto:
            continue
        file_part, _, anchor = target.partition("#")
        dest = (path.parent / file_part).resolve() if file_part else path
        if not dest.exists():
            broken.append(f"{path.name}:{lineno}: {target} (no such file)")
        elif anchor and dest.suffix == ".md" and anchor not in _anchors(dest):
            broken.append(f"{path.name}:{lineno}: {target} (no heading #{anchor} in {dest.name})")
    assert not broken, "\n".join(broken)


@pytest.mark.parametrize("path", MARKDOWN, ids=lambda p: p.name)
def test_every_table_row_has_as_many_cells_as_its_header(path):
    bad = []
    lines = _without_code_blocks(_text(path)).splitlines()
    for i, line in enumerate(lines):
        is_header = (line.startswith("|") and i + 1 < len(lines)
                     and re.fullmatch(r"\|(\s*:?-+:?\s*\|)+", lines[i + 1].strip()))
        if not is_header:
            continue
        width = len(_cells(line))
        j = i + 2
        while j < len(lines) and lines[j].startswith("|"):
            if len(_cells(lines[j])) != width:
                bad.append(f"{path.name}:{j + 1}: {len(_cells(lines[j]))} cells, the header has {width}")
            j += 1
    assert not bad, "\n".join(bad)


def test_cells_split_on_pipes_outside_code_only():
    assert _cells("| a | `b | c` | d \\| e |") == ["a", "`b | c`", "d | e"]
    assert _cells("| ``x `y` z`` | w |") == ["``x `y` z``", "w"]


# --- the placement figure and table ------------------------------------------------------------------

def _svg_texts() -> list[str]:
    tree = ET.parse(DOCS / "img" / "placement.svg")  # raises on malformed XML
    return ["".join(t.itertext()) for t in tree.iter(f"{SVG_NS}text")]


def test_placement_figure_labels_every_default_sensor_with_its_id():
    labels = " | ".join(_svg_texts())
    for binding in DEFAULT_BODY.sensors:
        label = f"{binding.sensor_id} {binding.segment.replace('_', ' ')}"
        assert label in labels, f"docs/img/placement.svg has no label {label!r}"
    assert (DOCS / "img" / "placement.svg").name in _text(DOCS / "placement.md")


#: Axis colours of the figure's board glyphs, and page directions as body axes (front view: the wearer's
#: left is the page's right, up is up, forward comes out of the page).
_AXIS_COLOURS = {"#dc2626": "X", "#16a34a": "Y", "#2563eb": "Z"}
_OUT_OF_PAGE = {"out": "+x", "in": "-x"}


def _glyph_mount(glyph: ET.Element) -> str:
    """The mount string a board glyph draws: which board axis points along body x, y and z."""
    towards: dict[str, str] = {}  # body axis with sign -> board axis
    for line in glyph.iter(f"{SVG_NS}line"):
        axis = _AXIS_COLOURS[line.get("stroke")]
        dx = float(line.get("x2")) - float(line.get("x1"))
        dy = float(line.get("y2")) - float(line.get("y1"))
        body = ("+y" if dx > 0 else "-y") if abs(dx) > abs(dy) else ("-z" if dy > 0 else "+z")
        towards[body] = axis
    for use in glyph.iter(f"{SVG_NS}use"):
        m = re.fullmatch(r"#(out|in)([XYZ])", use.get("{http://www.w3.org/1999/xlink}href"))
        towards[_OUT_OF_PAGE[m.group(1)]] = m.group(2)
    out = ""
    for body in "xyz":
        if f"+{body}" in towards:
            out += "+" + towards[f"+{body}"]
        else:
            out += "-" + towards[f"-{body}"]
    return out


def test_each_board_in_the_figure_points_its_axes_as_its_label_says():
    tree = ET.parse(DOCS / "img" / "placement.svg")
    href = "{http://www.w3.org/1999/xlink}href"
    glyphs = {g.get("id"): _glyph_mount(g) for g in tree.iter(f"{SVG_NS}g") if (g.get("id") or "").startswith("board")}
    boards = [(float(u.get("x")), float(u.get("y")), u.get(href)[1:]) for u in tree.iter(f"{SVG_NS}use")
              if u.get(href, "").startswith("#board")]
    labels = [(float(t.get("x")), float(t.get("y")), "".join(t.itertext())) for t in tree.iter(f"{SVG_NS}text")
              if "mount:" in "".join(t.itertext())]
    leaders = [tuple(map(float, re.findall(r"-?\d+(?:\.\d+)?", p.get("d")))) for p in tree.iter(f"{SVG_NS}path")
               if re.fullmatch(r"M[\d.]+,[\d.]+ L[\d.]+,[\d.]+", p.get("d") or "")]
    checked = 0
    for x0, y0, x1, y1 in leaders:
        bx, by, glyph = min(boards, key=lambda b: (b[0] - x0) ** 2 + (b[1] - y0) ** 2)
        if (bx - x0) ** 2 + (by - y0) ** 2 > 60 ** 2:
            continue  # not a leader line from a board
        lx, ly, label = min(labels, key=lambda t: (t[0] - x1) ** 2 + (t[1] - y1) ** 2)
        drawn = _glyph_mount(next(g for g in tree.iter(f"{SVG_NS}g") if g.get("id") == glyph))
        assert f'mount: "{drawn}"' in label, f"board at ({bx}, {by}) draws {drawn}, its label says {label!r}"
        Mount.parse(drawn)
        checked += 1
    assert checked == len(boards) == len(labels) == 13
    assert set(glyphs.values()) >= {"+Z+X+Y", "-X+Z+Y", "+X-Z+Y", "+X+Y+Z"}


def test_body_configurations_in_the_docs_parse():
    import yaml

    from bodypad.files.body_config import parse_body_config

    blocks = [(path.name, block) for path in MARKDOWN
              for block in re.findall(r"^```\n(version: 1\n.*?)^```", _text(path), flags=re.M | re.S)]
    assert len(blocks) >= 3, f"expected the body configuration examples, found {len(blocks)}"
    for name, block in blocks:
        config = parse_body_config(yaml.safe_load(block), name)  # raises BodyConfigError naming the problem
        assert len(config.sensors) == block.count("{id: ")


def test_mounts_in_the_figure_and_the_placement_table_are_rotations_and_agree():
    figure = {}
    for text in _svg_texts():
        m = re.match(r"(\d+) ([a-z ]+?)(?:[a-z]+ [a-z, ]+)?mount: \"([+-][XYZ][+-][XYZ][+-][XYZ])\"", text)
        if m:
            figure[int(m.group(1))] = m.group(3)
    table = {}
    for line in _text(DOCS / "placement.md").splitlines():
        m = re.match(r"^\| (\d+) \| `([a-z_]+)` \|.*\| `\"([+-XYZ]{6})\"` \|$", line)
        if m:
            table[int(m.group(1))] = (m.group(2), m.group(3))
    ids = [b.sensor_id for b in DEFAULT_BODY.sensors]
    assert sorted(table) == ids and sorted(figure) == ids
    for binding in DEFAULT_BODY.sensors:
        segment, mount = table[binding.sensor_id]
        assert segment == binding.segment
        assert figure[binding.sensor_id] == mount, f"sensor {binding.sensor_id}: figure and table disagree"
        Mount.parse(mount)  # raises MountError for a malformed mount or a mirror image
