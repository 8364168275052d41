"""Build the co-simulation units into FMI 2.0 FMUs with pythonfmu.

Each FMU bundles the domain library (``irb140``), the units' support module
and a build record (library version, source digest, default controller
gains); it needs numpy, scipy and pythonfmu's runtime from its host. After
pythonfmu has written an FMU, its model description is completed:
``ModelStructure/Outputs`` gets each output's input ``dependencies`` (from
the unit class's ``output_dependencies``), which is how a master knows that
the plant's outputs are states and orders the units within a step.
"""

from __future__ import annotations

import json
import pathlib
import shutil
import sys
import tempfile
import xml.etree.ElementTree as ET
import zipfile

import irb140
from irb140.provenance import PACKAGE_DIR, source_digest

HERE = pathlib.Path(__file__).resolve().parent
SUPPORT = HERE / "irb140_unit_support.py"

#: FMU name -> unit script, relative to this folder.
UNITS = {
    "plant": "plant/irb140_plant_unit.py",
    "trajectory": "trajectory/irb140_trajectory_unit.py",
    "controller": "controller/irb140_orbital_controller_unit.py",
    "pd_controller": "controller/irb140_pd_controller_unit.py",
    "sensor": "sensor/irb140_sensor_unit.py",
}

BUILD_INFO = "irb140_build.json"


class BuildError(RuntimeError):
    """An FMU could not be built."""


def current_digest() -> str:
    """Digest of the library and support sources the FMUs would bundle now (checked by each unit at run time)."""
    return source_digest((SUPPORT.read_bytes(),))


def build_digest() -> str:
    """Digest of everything an FMU is built from: the library, the support module, every unit and this builder.

    A cached FMU is reused only when its build record carries this digest.
    """
    scripts = tuple((HERE / script).read_bytes() for script in sorted(UNITS.values()))
    return source_digest((SUPPORT.read_bytes(), pathlib.Path(__file__).read_bytes()) + scripts)


def default_controller_gains() -> dict:
    """Default gains of the orbital controller: the discrete LQR design for Gauss–Seidel timing."""
    from irb140.gains import feedback_design
    from irb140.parameters import SAMPLE_TIME

    gains = feedback_design(SAMPLE_TIME).gains
    out: dict = {"timing": gains.timing, "integral_max": gains.integral_max, "tangential_max": gains.tangential_max,
                 "position_filter": gains.position_filter}
    for name in ("wp", "wd", "wi", "wu"):
        for i, v in enumerate(getattr(gains, name)):
            out[f"{name}{i + 1}"] = v
    return out


def _complete_model_description(fmu: pathlib.Path, dependencies: dict[str, list[str]]) -> None:
    """Add ``dependencies`` to ``ModelStructure/Outputs`` inside an FMU archive."""
    with zipfile.ZipFile(fmu) as zin:
        entries = {info.filename: zin.read(info.filename) for info in zin.infolist()}
    root = ET.fromstring(entries["modelDescription.xml"])
    variables = root.find("ModelVariables")
    index = {sv.get("name"): k + 1 for k, sv in enumerate(variables.findall("ScalarVariable"))}
    structure = root.find("ModelStructure")
    outputs = structure.find("Outputs")
    for unknown in outputs.findall("Unknown"):
        name = variables.findall("ScalarVariable")[int(unknown.get("index")) - 1].get("name")
        deps = dependencies.get(name)
        if deps is not None:
            unknown.set("dependencies", " ".join(str(index[d]) for d in deps))
            unknown.set("dependenciesKind", " ".join("dependent" for _ in deps))
            if not deps:
                del unknown.attrib["dependenciesKind"]
    entries["modelDescription.xml"] = ET.tostring(root, encoding="utf-8", xml_declaration=True)
    with zipfile.ZipFile(fmu, "w", zipfile.ZIP_DEFLATED) as zout:
        for name, data in entries.items():
            zout.writestr(name, data)


def _unit_class(script: pathlib.Path):
    import importlib.util

    from pythonfmu import Fmi2Slave

    for folder in (str(HERE), str(script.parent)):
        if folder not in sys.path:
            sys.path.insert(0, folder)
    spec = importlib.util.spec_from_file_location(script.stem, script)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    classes = [c for c in vars(module).values() if isinstance(c, type) and issubclass(c, Fmi2Slave) and c is not Fmi2Slave]
    return classes[0]


def build_unit(name: str, out_dir: pathlib.Path, info: dict) -> pathlib.Path:
    """Build one unit into ``out_dir/<name>.fmu``.

    Parameters
    ----------
    name : str
        A key of :data:`UNITS`.
    out_dir : Path
        Destination folder.
    info : dict
        The build record written into the FMU's resources.

    Returns
    -------
    Path
        The FMU file.
    """
    from pythonfmu.builder import FmuBuilder

    script = HERE / UNITS[name]
    out_dir.mkdir(parents=True, exist_ok=True)
    dest = out_dir / f"{name}.fmu"
    cls = _unit_class(script)
    with tempfile.TemporaryDirectory(prefix="irb140_fmu_") as tmp:
        record = pathlib.Path(tmp) / BUILD_INFO
        record.write_text(json.dumps(info, indent=2))
        library = pathlib.Path(tmp) / "irb140"
        shutil.copytree(PACKAGE_DIR, library, ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
        try:
            FmuBuilder.build_FMU(script, dest=dest, project_files=[library, SUPPORT, record])
        except Exception as err:  # pythonfmu raises bare exceptions
            raise BuildError(f"building {name}.fmu failed: {err}") from err
    _complete_model_description(dest, getattr(cls, "output_dependencies", {}))
    return dest


def build_all(out_dir: str | pathlib.Path, names=tuple(UNITS)) -> dict[str, pathlib.Path]:
    """Build every unit into ``out_dir``; returns ``{name: fmu path}``."""
    out = pathlib.Path(out_dir)
    info = {
        "version": irb140.__version__,
        "digest": current_digest(),
        "build_digest": build_digest(),
        "controller_defaults": default_controller_gains(),
    }
    return {name: build_unit(name, out, info) for name in names}


def fmu_digest(fmu: str | pathlib.Path, key: str = "build_digest") -> str | None:
    """A digest recorded in an FMU's build record (``build_digest`` or ``digest``), or None."""
    try:
        with zipfile.ZipFile(fmu) as z:
            return json.loads(z.read(f"resources/{BUILD_INFO}"))[key]
    except (OSError, KeyError, zipfile.BadZipFile, ValueError):
        return None


def up_to_date(out_dir: str | pathlib.Path, names=tuple(UNITS)) -> bool:
    """True when every FMU in ``out_dir`` was built from the current sources (library, units, builder)."""
    digest = build_digest()
    return all(fmu_digest(pathlib.Path(out_dir) / f"{n}.fmu") == digest for n in names)


def ensure_built(out_dir: str | pathlib.Path) -> dict[str, pathlib.Path]:
    """Reuse the FMUs in ``out_dir`` if current, else build them."""
    out = pathlib.Path(out_dir)
    if up_to_date(out):
        return {name: out / f"{name}.fmu" for name in UNITS}
    return build_all(out)
