"""Systems as SSP 1.0 packages (System Structure and Parameterization, Modelica Association).

An ``.ssp`` file is a zip archive holding ``SystemStructure.ssd`` and, under
``resources/``, the FMUs. :func:`write_ssp` writes a :class:`SystemSpec` as
one; :func:`read_ssp` reads one back into the dictionary form of a system
description (:func:`irb140_orchestrator.system.system_from_dict`), so a package runs
in this master exactly as the description it came from.

What goes where in the SSD:

* every unit is an ``ssd:Component`` (``application/x-fmu-sharedlibrary``)
  with a connector for each of its FMU's inputs, outputs and parameters (type
  and unit from the model description; String parameters only where they are
  set) and one inline ``ssd:ParameterBinding``
  holding one ``ssv:ParameterSet`` with every value the master sets (tools
  such as libcosim apply only a component's first set by default);
* every connection is an ``ssd:Connection``; the units used are ``ssd:Units``;
* ``ssd:DefaultExperiment`` holds the start and stop times; two annotations
  hold what SSP 1.0 has no element for: the communication step, as the Open
  Simulation Platform's ``osp:FixedStepAlgorithm`` (which libcosim reads), and
  this master's own settings (``mode``, ``stop_when``, ``guards``, the system's
  name as given) under the type :data:`MASTER_ANNOTATION`;
* the system's first annotation is OpenModelica's (:data:`OMS_ANNOTATION`): the
  fixed-step master and its step, which OMSimulator reads (it matches the
  ``oms:`` and ``ssc:`` prefixes literally, and takes only the first annotation);
* the structure and the system are named by an identifier
  (``[A-Za-z][A-Za-z0-9_]*``, :func:`identifier`), which OMSimulator requires.

Reals are written with ``repr`` so that they read back bit for bit.
"""

from __future__ import annotations

import datetime
import math
import pathlib
import re
import xml.etree.ElementTree as ET
import zipfile
from dataclasses import dataclass

from .errors import SystemError_
from .system import SystemSpec

SSD = "http://ssp-standard.org/SSP1/SystemStructureDescription"
SSC = "http://ssp-standard.org/SSP1/SystemStructureCommon"
SSV = "http://ssp-standard.org/SSP1/SystemStructureParameterValues"
OSP = "http://opensimulationplatform.com/SSP/OSPAnnotations"
MASTER = "urn:irb140-topp:orchestrator:1"
#: Annotation type of this master's settings (reverse domain name notation, as SSP asks).
MASTER_ANNOTATION = "org.irb140-topp.orchestrator"
OSP_ANNOTATION = "com.opensimulationplatform"
OMS = "https://raw.githubusercontent.com/OpenModelica/OMSimulator/master/schema/oms.xsd"
#: OpenModelica's annotation type (OMSimulator's system settings).
OMS_ANNOTATION = "org.openmodelica"
SSD_NAME = "SystemStructure.ssd"
FMU_TYPE = "application/x-fmu-sharedlibrary"

for _prefix, _uri in (("ssd", SSD), ("ssc", SSC), ("ssv", SSV), ("osp", OSP), ("master", MASTER), ("oms", OMS)):
    ET.register_namespace(_prefix, _uri)

_KINDS = {"input": "input", "output": "output", "parameter": "parameter"}
_BASE_UNITS = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")


def _q(ns: str, tag: str) -> str:
    return f"{{{ns}}}{tag}"


def identifier(name: str) -> str:
    """An identifier (``[A-Za-z][A-Za-z0-9_]*``) for a name: other characters become ``_``, and a
    name that does not start with a letter gets an ``s_`` in front (``hc-s`` -> ``hc_s``)."""
    out = re.sub(r"[^A-Za-z0-9_]", "_", name)
    return out if out[:1].isalpha() else f"s_{out}"


def _value_element(parent: ET.Element, value, where: str) -> None:
    if isinstance(value, bool):
        ET.SubElement(parent, _q(SSV, "Boolean"), value="true" if value else "false")
    elif isinstance(value, int):
        ET.SubElement(parent, _q(SSV, "Integer"), value=str(value))
    elif isinstance(value, float):
        if not math.isfinite(value):
            raise SystemError_(f"{where} = {value!r}: an SSP parameter must be finite")
        ET.SubElement(parent, _q(SSV, "Real"), value=repr(value))
    elif isinstance(value, str):
        ET.SubElement(parent, _q(SSV, "String"), value=value)
    else:
        raise SystemError_(f"{where} = {value!r}: not a Real, Integer, Boolean or String")


def _model(fmu: pathlib.Path, unit: str):
    from fmpy import read_model_description

    if not fmu.is_file():
        raise SystemError_(f"unit {unit}: FMU file {str(fmu)!r} not found")
    try:
        return read_model_description(str(fmu))
    except Exception as err:  # fmpy raises bare exceptions for broken archives
        raise SystemError_(f"unit {unit}: cannot read {str(fmu)!r} as an FMU ({err})") from None


def _resource_names(system: SystemSpec) -> dict[str, str]:
    """Unit name -> path inside the package (one copy of each FMU file; names kept unique)."""
    by_file: dict[pathlib.Path, str] = {}
    taken: set[str] = set()
    out = {}
    for unit in system.units:
        path = unit.fmu.resolve()
        if path not in by_file:
            name = path.name
            if name in taken:
                name = f"{unit.name}_{name}"
            taken.add(name)
            by_file[path] = f"resources/{name}"
        out[unit.name] = by_file[path]
    return out


def ssd_tree(
    system: SystemSpec,
    name: str,
    description: str = "",
    generation_tool: str = "",
    resources: dict[str, str] | None = None,
) -> ET.Element:
    """The ``SystemStructure.ssd`` of a system, as an element tree.

    Parameters
    ----------
    system : SystemSpec
        The system; its FMUs are read for connectors and units.
    name : str
        Name of the system (kept in this master's annotation); the system structure and the
        system are named :func:`identifier` of it.
    description : str
        One line shown by tools.
    generation_tool : str
        Written as ``generationTool``.
    resources : dict, optional
        Unit name -> path of its FMU inside the package (default: ``resources/<file name>``).

    Raises
    ------
    SystemError_
        An FMU that cannot be read, or a parameter value SSP cannot hold.
    """
    resources = resources or _resource_names(system)
    title, name = name, identifier(name)
    root = ET.Element(
        _q(SSD, "SystemStructureDescription"),
        {
            "version": "1.0",
            "name": name,
            "generationDateAndTime": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"),
        },
    )
    if generation_tool:
        root.set("generationTool", generation_tool)
    sys_el = ET.SubElement(root, _q(SSD, "System"), {"name": name})
    if description:
        sys_el.set("description", description)
    elements = ET.SubElement(sys_el, _q(SSD, "Elements"))
    units_used: dict[str, object] = {}
    for unit in system.units:
        _component(elements, unit, resources[unit.name], units_used)
    if system.connections:
        conns = ET.SubElement(sys_el, _q(SSD, "Connections"))
        for c in system.connections:
            ET.SubElement(
                conns,
                _q(SSD, "Connection"),
                {
                    "startElement": c.src_unit,
                    "startConnector": c.src_var,
                    "endElement": c.dst_unit,
                    "endConnector": c.dst_var,
                },
            )
    annotations = ET.SubElement(sys_el, _q(SSD, "Annotations"))
    oms = ET.SubElement(
        ET.SubElement(annotations, _q(SSC, "Annotation"), {"type": OMS_ANNOTATION}), _q(OMS, "Annotations")
    )
    ET.SubElement(
        ET.SubElement(oms, _q(OMS, "SimulationInformation")),
        _q(OMS, "FixedStepMaster"),
        {"description": "oms-ma", "stepSize": repr(float(system.step))},
    )
    if units_used:
        _units_element(root, units_used)
    experiment = ET.SubElement(
        root, _q(SSD, "DefaultExperiment"), {"startTime": "0.0", "stopTime": repr(float(system.stop_time))}
    )
    notes = ET.SubElement(experiment, _q(SSD, "Annotations"))
    osp = ET.SubElement(notes, _q(SSC, "Annotation"), {"type": OSP_ANNOTATION})
    ET.SubElement(
        ET.SubElement(osp, _q(OSP, "Algorithm")),
        _q(OSP, "FixedStepAlgorithm"),
        {"baseStepSize": repr(float(system.step))},
    )
    own = ET.SubElement(notes, _q(SSC, "Annotation"), {"type": MASTER_ANNOTATION})
    master = ET.SubElement(own, _q(MASTER, "Master"), {"mode": system.mode, "name": title})
    for unit_name, var in system.stop_when:
        ET.SubElement(master, _q(MASTER, "StopWhen"), {"variable": f"{unit_name}.{var}"})
    for g in system.guards:
        ET.SubElement(master, _q(MASTER, "Guard"), {"variable": f"{g.unit}.{g.variable}", "absMax": repr(g.abs_max)})
    ET.indent(root)
    return root


def _component(elements: ET.Element, unit, source: str, units_used: dict) -> None:
    """One unit's ``Component``: its connectors (a String nobody sets left out), their types and
    units (collected in ``units_used``), and the parameter values the system sets."""
    md = _model(unit.fmu, unit.name)
    definitions = {u.name: u for u in md.unitDefinitions}
    comp = ET.SubElement(elements, _q(SSD, "Component"), {"name": unit.name, "type": FMU_TYPE, "source": source})
    connectors = ET.SubElement(comp, _q(SSD, "Connectors"))
    types = {}
    for var in md.modelVariables:
        kind = _KINDS.get(var.causality)
        if kind is None or (var.type == "String" and var.name not in unit.parameters):
            continue  # a String connector nobody sets is left out (OMSimulator cannot import one)
        types[var.name] = var.type
        conn = ET.SubElement(connectors, _q(SSD, "Connector"), {"name": var.name, "kind": kind})
        if var.description:
            conn.set("description", var.description)
        type_el = ET.SubElement(conn, _q(SSC, var.type if var.type != "Enumeration" else "Integer"))
        if var.type == "Real" and var.unit:
            type_el.set("unit", var.unit)
            units_used.setdefault(var.unit, definitions.get(var.unit))
    if unit.parameters:
        bindings = ET.SubElement(comp, _q(SSD, "ParameterBindings"))
        values = ET.SubElement(ET.SubElement(bindings, _q(SSD, "ParameterBinding")), _q(SSD, "ParameterValues"))
        pset = ET.SubElement(values, _q(SSV, "ParameterSet"), {"version": "1.0", "name": unit.name})
        params = ET.SubElement(pset, _q(SSV, "Parameters"))
        for key, value in unit.parameters.items():
            where = f"units.{unit.name}.parameters.{key}"
            if types.get(key) == "Real" and isinstance(value, int) and not isinstance(value, bool):
                value = float(value)
            _value_element(ET.SubElement(params, _q(SSV, "Parameter"), {"name": key}), value, where)


def _units_element(root: ET.Element, units_used: dict) -> None:
    """The ``Units`` of the connectors, each with its base unit from the FMU's definition."""
    units_el = ET.SubElement(root, _q(SSD, "Units"))
    for unit_name, definition in sorted(units_used.items()):
        base = ET.SubElement(ET.SubElement(units_el, _q(SSC, "Unit"), {"name": unit_name}), _q(SSC, "BaseUnit"))
        b = getattr(definition, "baseUnit", None)
        if b is not None:
            for key in _BASE_UNITS:
                if getattr(b, key, 0):
                    base.set(key, str(getattr(b, key)))
            if b.factor != 1.0:
                base.set("factor", repr(float(b.factor)))
            if b.offset != 0.0:
                base.set("offset", repr(float(b.offset)))


def validate_ssd(data: bytes) -> None:
    """Check an SSD against the SSP 1.0 XML schemas (those fmpy ships).

    Raises
    ------
    SystemError_
        With the first violation, its line and the schema's message.
    """
    from fmpy.ssp import ssd as fmpy_ssd
    from lxml import etree

    schema_file = pathlib.Path(fmpy_ssd.__file__).parent / "schema" / "SystemStructureDescription.xsd"
    schema = etree.XMLSchema(file=str(schema_file))
    try:
        root = etree.fromstring(data)
    except etree.XMLSyntaxError as err:
        raise SystemError_(f"{SSD_NAME}: not well-formed XML ({err})") from None
    if not schema.validate(root):
        entry = schema.error_log[0]
        raise SystemError_(f"{SSD_NAME}, line {entry.line}: not valid SSP 1.0 ({entry.message})")


def write_ssp(
    system: SystemSpec, path: str | pathlib.Path, name: str, description: str = "", generation_tool: str = ""
) -> pathlib.Path:
    """Write a system as an SSP 1.0 package (validated against the SSP schemas).

    Parameters
    ----------
    system : SystemSpec
        Units (their FMUs are copied into ``resources/``), parameters, connections, step,
        stop time and the master's settings.
    path : path
        The ``.ssp`` file to write.
    name, description, generation_tool : str
        See :func:`ssd_tree`.

    Returns
    -------
    pathlib.Path
        ``path``.

    Raises
    ------
    SystemError_
        An FMU that cannot be read, a value SSP cannot hold, or (a bug) an invalid SSD.
    """
    out = pathlib.Path(path)
    resources = _resource_names(system)
    root = ssd_tree(system, name, description, generation_tool, resources)
    data = ET.tostring(root, encoding="UTF-8", xml_declaration=True)
    validate_ssd(data)
    tmp = out.with_name(out.name + ".part")
    with zipfile.ZipFile(tmp, "w", compression=zipfile.ZIP_DEFLATED) as zf:
        zf.writestr(SSD_NAME, data)
        written = set()
        for unit in system.units:
            target = resources[unit.name]
            if target not in written:
                zf.write(unit.fmu, target)
                written.add(target)
    tmp.replace(out)
    return out


def _number(text: str | None, where: str) -> float:
    try:
        value = float(text)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise SystemError_(f"{where} = {text!r}: not a number") from None
    if not math.isfinite(value):
        raise SystemError_(f"{where} = {text!r}: must be finite")
    return value


def _parameter_value(param: ET.Element, where: str):
    for child in param:
        tag = child.tag.split("}")[-1]
        text = child.get("value")
        if tag == "Real":
            return _number(text, where)
        if tag in ("Integer", "Enumeration"):
            try:
                return int(text)  # type: ignore[arg-type]
            except (TypeError, ValueError):
                raise SystemError_(f"{where} = {text!r}: not a whole number") from None
        if tag == "Boolean":
            if text not in ("true", "false", "1", "0"):
                raise SystemError_(f"{where} = {text!r}: not true or false")
            return text in ("true", "1")
        if tag == "String":
            return text or ""
        raise SystemError_(f"{where}: {tag} parameters are not supported")
    raise SystemError_(f"{where}: the parameter has no value")


def _parameter_set(pset: ET.Element, unit: str) -> dict:
    values = {}
    for param in pset.findall(f"{{{SSV}}}Parameters/{{{SSV}}}Parameter"):
        key = param.get("name", "")
        values[key] = _parameter_value(param, f"{unit}.{key}")
    return values


@dataclass(frozen=True)
class Package:
    """An SSP package read by :func:`read_ssp`.

    Attributes
    ----------
    name : str
        Of its system, as given when it was written (this master's annotation), else the SSD's.
    description : str
        Of its system.
    system : dict
        The system description (for :func:`irb140_orchestrator.system.system_from_dict`), its FMUs
        extracted.
    """

    name: str
    description: str
    system: dict


def read_ssp(path: str | pathlib.Path, extract_to: str | pathlib.Path) -> Package:
    """Read an SSP 1.0 package into the dictionary form of a system description.

    The FMUs are extracted under ``extract_to`` (which must outlive the run). A component's
    first parameter set is applied (inline or from an ``.ssv`` file in the package), as
    libcosim does. The step is the OSP fixed-step annotation's (default 4 ms), the stop time the
    default experiment's; this master's own annotation, when present, gives ``mode``,
    ``stop_when`` and ``guards``.

    Raises
    ------
    SystemError_
        A file that is not an SSP package, an SSD that is not valid SSP 1.0, or what this master
        cannot run (nested systems, transformations on connections, components that are not FMUs).
    """
    file = pathlib.Path(path)
    where = str(file)
    if not file.is_file():
        raise SystemError_(f"SSP package {where!r}: file not found")
    try:
        with zipfile.ZipFile(file) as zf:
            try:
                data = zf.read(SSD_NAME)
            except KeyError:
                raise SystemError_(f"SSP package {where!r}: no {SSD_NAME} inside") from None
            validate_ssd(data)
            zf.extractall(extract_to)
    except zipfile.BadZipFile:
        raise SystemError_(f"SSP package {where!r}: not a zip archive") from None
    base = pathlib.Path(extract_to)
    root = ET.fromstring(data)
    system = root.find(f"{{{SSD}}}System")
    if system.find(f"{{{SSD}}}Elements/{{{SSD}}}System") is not None:
        raise SystemError_(f"SSP package {where!r}: nested systems are not supported")
    units = []
    for comp in system.findall(f"{{{SSD}}}Elements/{{{SSD}}}Component"):
        name, source = comp.get("name", ""), comp.get("source", "")
        if comp.get("type", FMU_TYPE) != FMU_TYPE:
            raise SystemError_(f"component {name}: type {comp.get('type')!r} is not an FMU")
        params: dict = {}
        binding = comp.find(f"{{{SSD}}}ParameterBindings/{{{SSD}}}ParameterBinding")
        if binding is not None:
            if binding.get("source"):
                ssv = base / binding.get("source")
                try:
                    pset = ET.parse(ssv).getroot()
                except (OSError, ET.ParseError) as err:
                    raise SystemError_(f"component {name}: parameter file {binding.get('source')!r} ({err})") from None
                params = _parameter_set(pset, name)
            else:
                pset = binding.find(f"{{{SSD}}}ParameterValues/{{{SSV}}}ParameterSet")
                params = _parameter_set(pset, name) if pset is not None else {}
            prefix = binding.get("prefix", "")
            if prefix:
                params = {k[len(prefix) :] if k.startswith(prefix) else k: v for k, v in params.items()}
        units.append({"name": name, "fmu": str(base / source), "parameters": params})
    connections = []
    for c in system.findall(f"{{{SSD}}}Connections/{{{SSD}}}Connection"):
        text = f"{c.get('startElement')}.{c.get('startConnector')} -> {c.get('endElement')}.{c.get('endConnector')}"
        if c.get("startElement") is None or c.get("endElement") is None:
            raise SystemError_(f"connection {text}: connections to the system's own connectors are not supported")
        if len(c):
            raise SystemError_(f"connection {text}: transformations on connections are not supported")
        connections.append(text)
    out: dict = {"units": units, "connections": connections, "step": 0.004}
    title = root.get("name", "")
    experiment = root.find(f"{{{SSD}}}DefaultExperiment")
    if experiment is not None:
        if experiment.get("stopTime") is not None:
            out["stop_time"] = _number(experiment.get("stopTime"), "DefaultExperiment.stopTime")
        start = experiment.get("startTime")
        if start is not None and _number(start, "DefaultExperiment.startTime") != 0.0:
            raise SystemError_(f"DefaultExperiment.startTime = {start!r}: this master starts at 0")
        for note in experiment.findall(f"{{{SSD}}}Annotations/{{{SSC}}}Annotation"):
            if note.get("type") == OSP_ANNOTATION:
                algorithm = note.find(f"{{{OSP}}}Algorithm/{{{OSP}}}FixedStepAlgorithm")
                if algorithm is not None:
                    out["step"] = _number(algorithm.get("baseStepSize"), "osp:FixedStepAlgorithm.baseStepSize")
            elif note.get("type") == MASTER_ANNOTATION:
                master = note.find(f"{{{MASTER}}}Master")
                if master is None:
                    continue
                out["mode"] = master.get("mode", "gauss-seidel")
                title = master.get("name", title)
                out["stop_when"] = [s.get("variable") for s in master.findall(f"{{{MASTER}}}StopWhen")]
                out["guards"] = [
                    {"variable": g.get("variable"), "abs_max": _number(g.get("absMax"), "Guard.absMax")}
                    for g in master.findall(f"{{{MASTER}}}Guard")
                ]
    return Package(title, system.get("description", ""), out)
