"""Tier 3: what ships inside every built FMU beside its model: the documentation page and the icon.

The page's variable table is generated from the same variable specs as the
modelDescription; these tests read both back from each built FMU (both kinds,
when the native build is there) and compare every variable's name, causality,
type, unit, start, min, max and description. The page must be well-formed
(it is parsed as XML) and state the model, the conventions, the errors and
what a host needs. The icon must be a PNG at the archive root that decodes
to a sensible picture.
"""
from __future__ import annotations

import io
import math
import zipfile
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from airsusp_fmu.export import fmu_docs
from airsusp_fmu.export.common import load_slave

pytestmark = pytest.mark.fmu


@pytest.fixture(scope="session")
def all_fmus(fmu_paths, body_fmu):
    """(kind, path) of every built FMU: the pythonfmu ones, and the native ones when that build exists."""
    out = [("python", p) for p in fmu_paths.values()] + [("python", body_fmu)]
    try:
        from airsusp_fmu.export.native import native_path
    except ImportError:
        return out
    return out + [("native", native_path(p.parent, p.stem)) for p in (*fmu_paths.values(), body_fmu)
                  if native_path(p.parent, p.stem).is_file()]


def _entries(path):
    with zipfile.ZipFile(path) as z:
        return (z.read("modelDescription.xml"), z.read(fmu_docs.DOC_ENTRY).decode("utf-8"),
                z.read(fmu_docs.ICON_ENTRY))


def _md_variables(xml: bytes):
    rows = []
    for sv in ET.fromstring(xml).find("ModelVariables"):
        if sv.get("causality") == "local":  # a native FMU's Model Exchange states: docs/model_exchange.md
            continue
        t = sv[0]
        rows.append({"name": sv.get("name"), "causality": sv.get("causality"), "type": t.tag,
                     "unit": t.get("unit", ""), "start": t.get("start", ""), "min": t.get("min", ""),
                     "max": t.get("max", ""), "description": sv.get("description", "")})
    return rows


def _page_variables(page: str):
    root = ET.fromstring(page)  # well-formed, or this raises
    table = next(t for t in root.iter("table") if t.get("id") == "variables")
    head = [th.text for th in table.find("thead").iter("th")]
    assert tuple(head) == fmu_docs.COLUMNS
    return [{c: "".join(td.itertext()) for c, td in zip(head, tr.findall("td"))} for tr in table.find("tbody")]


def _same_value(kind, a, b):
    if a == "" or b == "":
        return a == b
    if kind == "Real":
        return float(a) == float(b) or (math.isnan(float(a)) and math.isnan(float(b)))
    return a == b


def test_every_fmu_ships_a_page_and_an_icon(all_fmus):
    names = {p.stem for _, p in all_fmus}
    assert {"BPRQuarterCar", "FAVQuarterCar", "PassiveQuarterCar", "BPRStrut", "FAVStrut", "SprungBody"} <= names
    for _, path in all_fmus:
        with zipfile.ZipFile(path) as z:
            assert {fmu_docs.DOC_ENTRY, fmu_docs.ICON_ENTRY} <= set(z.namelist()), path


def _disagreements(md, doc):
    """Every (variable, field, page value, modelDescription value) where the two differ."""
    if [r["name"] for r in doc] != [r["name"] for r in md]:
        return [("names", [r["name"] for r in doc], [r["name"] for r in md])]
    out = []
    for m, d in zip(md, doc):
        for key in ("causality", "type", "unit", "description"):
            if d[key] != m[key]:
                out.append((m["name"], key, d[key], m[key]))
        for key in ("start", "min", "max"):
            if not _same_value(m["type"], d[key], m[key]):
                out.append((m["name"], key, d[key], m[key]))
        if not d["rule"]:
            out.append((m["name"], "rule", "", "?"))
    return out


def test_page_table_agrees_with_the_model_description(all_fmus):
    for kind, path in all_fmus:
        xml, page, _ = _entries(path)
        assert _disagreements(_md_variables(xml), _page_variables(page)) == [], (kind, path)


def test_a_disagreeing_page_is_caught(fmu_paths):
    # one changed cell (a unit, a start value) is reported: the comparison can fail
    xml, page, _ = _entries(fmu_paths["BPRQuarterCar"])
    md = _md_variables(xml)
    for old, new in (("<td class='unit'>kg</td>", "<td class='unit'>g</td>"),
                     ("<td class='start'>500.0</td>", "<td class='start'>500.5</td>")):
        assert old in page
        assert _disagreements(md, _page_variables(page.replace(old, new, 1))), old


#: what each page must say: the architecture's equations by the paper's numbers
EQUATIONS = {"BPRQuarterCar": ("Eq. 2", "Eq. 4", "Eq. 16", "Eq. 25"), "BPRStrut": ("Eq. 2", "Eq. 14", "Eq. 16"),
             "FAVQuarterCar": ("Eq. 2", "Eq. 24", "Eq. 25"), "FAVStrut": ("Eq. 2", "Eq. 24"),
             "PassiveQuarterCar": ("Eq. 34",), "SprungBody": ("Eq. 15", "M z'' = F - M g"),
             "BPRQuarterCar2": ("Eq. 2", "Eq. 16", "m_u z_u'' = F_tyre - F", "lift_off"),
             "FAVQuarterCar2": ("Eq. 2", "Eq. 24", "m_u z_u'' = F_tyre - F", "lift_off"),
             "PassiveQuarterCar2": ("m_u z_u'' = F_tyre - F", "lift_off")}
SECTIONS = ("The model", "Interface and sign conventions", "Variables", "Errors", "What a host needs")
CONVENTIONS = ("x &gt; 0 extends the strut", "F &gt; 0 pushes the body up", "from the static\nequilibrium",
               "Pressures are absolute")


def test_page_states_model_conventions_errors_and_host(all_fmus):
    for kind, path in all_fmus:
        _, page, _ = _entries(path)
        headings = [h.text for h in ET.fromstring(page).iter("h2")]
        assert headings == list(SECTIONS), (path, headings)
        for text in EQUATIONS[path.stem] + CONVENTIONS:
            assert text in page, (path, text)
        assert "fmi2Error" in page and "fmi2Discard" in page and "fmi2Reset" in page
        host = "LD_PRELOAD" if kind == "python" else "sources/"
        assert host in page, (path, kind)


def _decode(png: bytes):
    import matplotlib.image as mpimg
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    return mpimg.imread(io.BytesIO(png), format="png")


def test_icon_decodes_to_a_drawing(all_fmus):
    icons = {}
    for _, path in all_fmus:
        img = _decode(_entries(path)[2])
        assert img.shape[:2] == (400, 400), path
        ink = (img[..., :3].mean(axis=2) < 0.5).mean()  # share of dark pixels: lines and labels
        assert 0.01 < ink < 0.5, (path, ink)
        icons.setdefault(path.stem, img)
    # each architecture draws its own composition
    for a, b in (("BPRQuarterCar", "FAVQuarterCar"), ("BPRQuarterCar", "BPRStrut"),
                 ("PassiveQuarterCar", "SprungBody")):
        assert not np.array_equal(icons[a], icons[b]), (a, b)


def test_composition_is_read_from_the_physics(staged_slaves):
    slaves = {n: load_slave(n, staged_slaves) for n in ("BPRQuarterCar", "FAVStrut", "SprungBody")}
    bpr = fmu_docs.composition(slaves["BPRQuarterCar"])
    assert bpr.cylinders == [("S",), ("DA", "DB")] and bpr.links == [("DA", "DB")] and bpr.mass and bpr.road
    fav = fmu_docs.composition(slaves["FAVStrut"])
    assert fav.cylinders == [("S",)] and fav.reservoirs == ["A"] and fav.links == [("S", "A")]
    assert not fav.mass and not fav.road
    assert fmu_docs.composition(slaves["SprungBody"]).force_element


def test_unknown_kind_is_refused(staged_slaves):
    with pytest.raises(ValueError, match="kind = 'java'"):
        fmu_docs.documentation_html(load_slave("BPRStrut", staged_slaves), "java")
