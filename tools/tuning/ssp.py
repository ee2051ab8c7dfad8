"""The whole two-robot system as an SSP 1.0 archive (System Structure and Parameterization).

Sources (committed): ``systems/ssp/SystemStructure.ssd`` and one parameter set per scenario
and component, ``systems/ssp/<set>/<component>.ssv``. Both are written by
:func:`write_sources` from the scenario files (scenarios/*.toml, the single source of the
start values) and the FMUs' modelDescription.xml (variable types); a test checks that the
committed files are what it writes. :func:`pack` zips them with the two FMUs into the
archive (build/cft.ssp by default; binaries are not committed)::

    SystemStructure.ssd
    resources/cft_plant.fmu
    resources/cft_controller.fmu
    resources/<set>/<component>.ssv

The system: components plant1, plant2 (resources/cft_plant.fmu) and controller1, controller2
(resources/cft_controller.fmu), and 24 connections —
plant_i.q_meas[j] → controller_i.q[j] and controller_k.q_other[j] (k ≠ i), and
controller_i.tau[j] → plant_i.tau[j]. The controller's tau depends directly on q and
q_other (direct feedthrough; the plant's q_meas does not depend on tau), so the loop has no
algebraic loop but its result depends on the master's ordering (see docs/tuning.md).

Parameter sets: every component has one ParameterBinding per set, each an SSV whose
ParameterSet is named after the set (``b-adaptive`` first, the default). This is the
convention of the OSP tools (libcosim takes a component's first binding, ecos applies the
sets of one name with ``init(parameter_set=...)``); note that SSP 1.0 itself says every
binding of an element applies, later ones overriding earlier ones, so a strictly conforming
importer would end with the *last* set (see docs/tuning.md).
"""

from __future__ import annotations

import pathlib
import xml.etree.ElementTree as ET
import zipfile
from typing import Any

from ..cftsync import scenario as sc
from ..cftsync.paths import FMU_FILES, REPO

SOURCES = REPO / "systems" / "ssp"
COMPONENTS = {"plant1": "plant", "plant2": "plant", "controller1": "controller", "controller2": "controller"}
JOINTS = range(1, 5)
STEP = 5e-4

#: The report's scenarios as parameter sets: set name -> (scenario file, variant or None).
#: The first one is the default.
SETS: dict[str, tuple[str, str | None]] = {
    "b-adaptive": ("b-adaptation", "adaptive"),
    "b-non-adaptive": ("b-adaptation", "non-adaptive"),
    "a-k-ramp": ("a-k-ramp", None),
    "c-adaptive": ("c-robust-noise", "adaptive"),
    "c-non-adaptive": ("c-robust-noise", "non-adaptive"),
    "d-adaptive": ("d-all-adaptive", "adaptive"),
    "d-non-adaptive": ("d-all-adaptive", "non-adaptive"),
}
DEFAULT_SET = next(iter(SETS))

NS = {
    "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
    "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
    "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
    "osp": "http://opensimulationplatform.com/SSP/OSPAnnotations",
}
for _prefix, _uri in NS.items():
    ET.register_namespace(_prefix, _uri)


def _q(tag: str) -> str:
    prefix, name = tag.split(":")
    return f"{{{NS[prefix]}}}{name}"


def connections() -> list[tuple[str, str, str, str]]:
    """(start element, start connector, end element, end connector) of the 24 connections."""
    out = []
    for i, other in ((1, 2), (2, 1)):
        for j in JOINTS:
            out.append((f"plant{i}", f"q_meas[{j}]", f"controller{i}", f"q[{j}]"))
            out.append((f"plant{i}", f"q_meas[{j}]", f"controller{other}", f"q_other[{j}]"))
            out.append((f"controller{i}", f"tau[{j}]", f"plant{i}", f"tau[{j}]"))
    return out


def fmu_variables(fmu: pathlib.Path) -> dict[str, dict[str, str]]:
    """name -> {type, causality, unit, start} from an FMU's modelDescription.xml."""
    with zipfile.ZipFile(fmu) as z:
        root = ET.fromstring(z.read("modelDescription.xml"))
    out = {}
    for sv in root.iter("ScalarVariable"):
        typ = next(iter(sv))
        out[sv.get("name")] = {"type": typ.tag, "causality": sv.get("causality", "local"),
                               "unit": typ.get("unit", ""), "start": typ.get("start")}
    return out


def _connectors(kind_of: str) -> list[tuple[str, str]]:
    if kind_of == "plant":
        return [(f"tau[{j}]", "input") for j in JOINTS] + [(f"q_meas[{j}]", "output") for j in JOINTS]
    return ([(f"q[{j}]", "input") for j in JOINTS] + [(f"q_other[{j}]", "input") for j in JOINTS]
            + [(f"tau[{j}]", "output") for j in JOINTS])


def _indent(elem: ET.Element) -> bytes:
    ET.indent(elem, space="  ")
    return b'<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(elem, encoding="utf-8") + b"\n"


def ssd_xml(variables: dict[str, dict[str, dict[str, str]]]) -> bytes:
    """SystemStructure.ssd. `variables`: kind ("plant"/"controller") -> fmu_variables()."""
    root = ET.Element(_q("ssd:SystemStructureDescription"), {"version": "1.0", "name": "cft"})
    system = ET.SubElement(root, _q("ssd:System"), {
        "name": "cft",
        "description": "Two CFT robots with their adaptive mutual-synchronization controllers "
                       "(2004 Eindhoven report): plant_i.q_meas -> controller_i.q and "
                       "controller_j.q_other, controller_i.tau -> plant_i.tau; step 0.5 ms. "
                       f"Parameter sets (one binding each per component): {', '.join(SETS)}.",
    })
    elements = ET.SubElement(system, _q("ssd:Elements"))
    for comp, kind in COMPONENTS.items():
        c = ET.SubElement(elements, _q("ssd:Component"), {
            "name": comp, "type": "application/x-fmu-sharedlibrary",
            "source": f"resources/{FMU_FILES[kind]}", "implementation": "CoSimulation"})
        conns = ET.SubElement(c, _q("ssd:Connectors"))
        for name, kind_ in _connectors(kind):
            var = variables[kind][name]
            if var["causality"] != kind_ or var["type"] != "Real":
                raise ValueError(f"{FMU_FILES[kind]}: {name} is {var}, expected a Real {kind_}")
            conn = ET.SubElement(conns, _q("ssd:Connector"), {"name": name, "kind": kind_})
            ET.SubElement(conn, _q("ssc:Real"))
        binds = ET.SubElement(c, _q("ssd:ParameterBindings"))
        for set_name in SETS:
            ET.SubElement(binds, _q("ssd:ParameterBinding"), {
                "type": "application/x-ssp-parameter-set", "source": f"resources/{set_name}/{comp}.ssv"})
    conns = ET.SubElement(system, _q("ssd:Connections"))
    for a, ac, b, bc in connections():
        ET.SubElement(conns, _q("ssd:Connection"),
                      {"startElement": a, "startConnector": ac, "endElement": b, "endConnector": bc})
    scen = sc.load(REPO / "scenarios" / f"{SETS[DEFAULT_SET][0]}.toml")
    exp = ET.SubElement(root, _q("ssd:DefaultExperiment"), {"startTime": "0.0", "stopTime": repr(scen.duration)})
    ann = ET.SubElement(ET.SubElement(exp, _q("ssd:Annotations")), _q("ssc:Annotation"),
                        {"type": "com.opensimulationplatform"})
    ET.SubElement(ET.SubElement(ann, _q("osp:Algorithm")), _q("osp:FixedStepAlgorithm"),
                  {"baseStepSize": repr(STEP)})
    return _indent(root)


def _ssv_value(typ: str, value: Any, name: str) -> str:
    if typ == "Real":
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise TypeError(f"{name}: Real expected, got {value!r}")
        return repr(float(value))
    if typ == "Integer":
        if isinstance(value, bool) or not isinstance(value, int):
            raise TypeError(f"{name}: Integer expected, got {value!r}")
        return str(value)
    if typ == "Boolean":
        if not isinstance(value, bool):
            raise TypeError(f"{name}: Boolean expected, got {value!r}")
        return "true" if value else "false"
    return str(value)


def ssv_xml(set_name: str, comp: str, values: dict[str, Any], variables: dict[str, dict[str, str]],
            description: str) -> bytes:
    root = ET.Element(_q("ssv:ParameterSet"), {"version": "1.0", "name": set_name,
                                                "description": description})
    params = ET.SubElement(root, _q("ssv:Parameters"))
    for name in sorted(values):
        if name not in variables:
            raise KeyError(f"{comp}: {name} is not a variable of its FMU")
        typ = variables[name]["type"]
        p = ET.SubElement(params, _q("ssv:Parameter"), {"name": name})
        ET.SubElement(p, _q(f"ssv:{typ}"), {"value": _ssv_value(typ, values[name], f"{comp}.{name}")})
    return _indent(root)


def _start(var: dict[str, str]) -> Any:
    """The modelDescription start value of a variable as a Python value."""
    text = var["start"]
    if text is None:
        raise ValueError(f"no start value: {var}")
    if var["type"] == "Real":
        return float(text)
    if var["type"] == "Integer":
        return int(text)
    if var["type"] == "Boolean":
        return text == "true"
    return text


def set_values() -> dict[str, dict[str, dict[str, Any]]]:
    """set name -> component -> the scenario's start values (as in the TOML files)."""
    out = {}
    for set_name, (scen_name, variant) in SETS.items():
        out[set_name] = sc.load(REPO / "scenarios" / f"{scen_name}.toml").variant(variant)
    return out


def sources(fmus: pathlib.Path) -> dict[str, bytes]:
    """Every source file (path relative to systems/ssp -> content).

    The sets are closed: each one gives every variable that any set gives for that
    component, with the FMU's own start value where its scenario sets nothing, so applying
    one set gives the same start values whatever was applied before it."""
    variables = {kind: fmu_variables(fmus / f) for kind, f in FMU_FILES.items()}
    out = {"SystemStructure.ssd": ssd_xml(variables)}
    given = set_values()
    names = {comp: set().union(*(given[s][comp] for s in SETS)) for comp in COMPONENTS}
    for set_name, (scen_name, variant) in SETS.items():
        scen = sc.load(REPO / "scenarios" / f"{scen_name}.toml")
        values = {comp: {n: given[set_name][comp].get(n, None) for n in names[comp]} for comp in COMPONENTS}
        for comp, kind in COMPONENTS.items():
            for n, v in values[comp].items():
                if v is None:
                    if n not in variables[kind]:
                        raise KeyError(f"{comp}: {n} is not a variable of {FMU_FILES[kind]}")
                    values[comp][n] = _start(variables[kind][n])
        windows = ", ".join(f"[{a:g}, {b:g}]" for a, b in scen.windows)
        desc = (f"scenarios/{scen_name}.toml" + (f", variant {variant}" if variant else "")
                + f": {scen.description}. Duration {scen.duration:g} s, error-index windows {windows}.")
        for comp, kind in COMPONENTS.items():
            out[f"{set_name}/{comp}.ssv"] = ssv_xml(set_name, comp, values[comp], variables[kind], desc)
    return out


def write_sources(fmus: pathlib.Path, dest: pathlib.Path = SOURCES) -> list[pathlib.Path]:
    written = []
    for rel, data in sources(fmus).items():
        path = dest / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(data)
        written.append(path)
    return written


def pack(out: pathlib.Path, fmus: pathlib.Path, src: pathlib.Path = SOURCES) -> pathlib.Path:
    """Zip the SSD, the SSVs and the two FMUs into an .ssp archive at `out`."""
    ssd = src / "SystemStructure.ssd"
    if not ssd.is_file():
        raise FileNotFoundError(f"{ssd} missing: run `python -m tools.tuning ssp --sources`")
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_suffix(".ssp.tmp")
    with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as z:
        z.write(ssd, "SystemStructure.ssd")
        for ssv in sorted(src.rglob("*.ssv")):
            z.write(ssv, f"resources/{ssv.relative_to(src).as_posix()}")
        for f in FMU_FILES.values():
            fmu = fmus / f
            if not fmu.is_file():
                raise FileNotFoundError(f"{fmu} missing: cargo run -p fmu-pack --release -- --out {fmus}")
            z.write(fmu, f"resources/{f}", compress_type=zipfile.ZIP_STORED)
    tmp.replace(out)
    return out
