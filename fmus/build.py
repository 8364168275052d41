"""Build the co-simulation units into FMI 2.0 FMUs with pythonfmu.

Each FMU bundles the domain library (``irb140``), the units' support module
and a build record (library version, source digest, default controller
gains, the build environment's site-packages); it runs on the numpy, scipy
and pythonfmu of its host's Python, or of the build environment.

After pythonfmu has written an FMU:

* its model description is completed: every output's input ``dependencies``
  in ``ModelStructure/Outputs`` (from the unit class's
  ``output_dependencies``: how a master knows that the plant's outputs are
  states and orders the units), the outputs in ``InitialUnknowns`` with the
  inputs and parameters they depend on, ``UnitDefinitions`` in SI base units
  and a ``unit`` on every Real variable;
* its Linux binary is replaced by the units' own C layer (``fmus/native``),
  compiled here with the system C compiler against this Python: it loads in
  a C host without LD_PRELOAD, refuses a wrong GUID and returns the FMI
  status codes (an exception is an fmi2Error, not an fmi2Fatal). Without a C
  compiler the FMU keeps pythonfmu's binary (Python hosts only) and the build
  says so.
"""

from __future__ import annotations

import contextlib
import json
import logging
import os
import pathlib
import shutil
import subprocess
import sys
import sysconfig
import tempfile
import xml.etree.ElementTree as ET
import zipfile

import irb140
from irb140.provenance import PACKAGE_DIR, source_digest
from irb140_fmus.irb140_unit_support import BUILD_INFO  # one name for the build record, in the FMU and here

HERE = pathlib.Path(__file__).resolve().parent
SUPPORT = HERE / "irb140_unit_support.py"
NATIVE = HERE / "native"

log = logging.getLogger(__name__)

#: Physical units: their SI base-unit exponents (FMI 2.0 section 2.2.2; ``1`` is dimensionless).
UNIT_DEFINITIONS: dict[str, dict[str, int]] = {
    "rad": {"rad": 1},
    "rad/s": {"rad": 1, "s": -1},
    "rad/s2": {"rad": 1, "s": -2},
    "N.m": {"kg": 1, "m": 2, "s": -2},
    "N.m/rad": {"kg": 1, "m": 2, "s": -2, "rad": -1},
    "N.m.s/rad": {"kg": 1, "m": 2, "s": -1, "rad": -1},
    "kg": {"kg": 1},
    "m": {"m": 1},
    "m/s2": {"m": 1, "s": -2},
    "s": {"s": 1},
    "1/s": {"s": -1},
    "1/s2": {"s": -2},
    "1/s3": {"s": -3},
    "1": {},
}

#: FMU name -> unit script, relative to this folder.
UNITS = {
    "plant": "plant/irb140_plant_unit.py",
    "trajectory": "trajectory/irb140_trajectory_unit.py",
    "controller": "controller/irb140_orbital_controller_unit.py",
    "pd_controller": "controller/irb140_pd_controller_unit.py",
    "sensor": "sensor/irb140_sensor_unit.py",
}


class BuildError(RuntimeError):
    """An FMU could not be built."""


def current_digest() -> str:
    """Digest of the library and support sources the FMUs would bundle now (checked by each unit at run time)."""
    return source_digest((SUPPORT.read_bytes(),))


def environment() -> dict:
    """The Python environment building the FMUs: its interpreter, prefix and version, and the
    versions of the packages a Python unit runs on (a cached FMU is reused only in the same one)."""
    import importlib.metadata
    import platform

    out = {"python": sys.executable, "prefix": sys.prefix, "version": platform.python_version()}
    for name in ("numpy", "scipy", "pythonfmu"):
        try:
            out[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            out[name] = ""
    return out


def environment_key() -> str:
    """A short digest of :func:`environment` (the default FMU cache keeps one folder per environment)."""
    import hashlib

    return hashlib.sha256(json.dumps(environment(), sort_keys=True).encode()).hexdigest()[:12]


def build_digest() -> str:
    """Digest of everything an FMU is built from: the library, the support module, every unit, this
    builder, and the Python environment it is built in.

    A cached FMU is reused only when its build record carries this digest.
    """
    scripts = tuple((HERE / script).read_bytes() for script in sorted(UNITS.values()))
    native = tuple(f.read_bytes() for f in sorted(NATIVE.glob("*.[ch]")))
    env = json.dumps(environment(), sort_keys=True).encode()
    return source_digest((SUPPORT.read_bytes(), pathlib.Path(__file__).read_bytes(), env) + scripts + native)


def default_controller_gains() -> dict:
    """Default gains of the orbital controller: the discrete LQR design, Gauss–Seidel timing."""
    from irb140.control.gains import feedback_design
    from irb140.model.parameters import SAMPLE_TIME

    gains = feedback_design(SAMPLE_TIME).gains
    out: dict = {
        "timing": 0,
        "delay_steps": 0,
        "integral_max": gains.integral_max,
        "tangential_max": gains.tangential_max,
        "position_filter": gains.position_filter,
    }
    for name in ("wp", "wd", "wi"):
        for i, v in enumerate(getattr(gains, name)):
            out[f"{name}{i + 1}"] = v
    return out


def _complete_model_description(
    fmu: pathlib.Path, dependencies: dict[str, list[str]], units: dict[str, str], starts: dict | None = None
) -> None:
    """Complete the model description inside an FMU archive (dependencies, initial unknowns, units,
    and the Real start values written exactly: pythonfmu rounds them to 16 digits, and a host
    that sets the start values would then run other numbers than the unit's own)."""
    with zipfile.ZipFile(fmu) as zin:
        entries = {info.filename: zin.read(info.filename) for info in zin.infolist()}
    root = ET.fromstring(entries["modelDescription.xml"])
    variables = root.find("ModelVariables")
    scalars = variables.findall("ScalarVariable")
    index = {sv.get("name"): k + 1 for k, sv in enumerate(scalars)}
    parameters = [k + 1 for k, sv in enumerate(scalars) if sv.get("causality") == "parameter"]
    structure = root.find("ModelStructure")
    outputs = structure.find("Outputs")
    output_deps = {}
    for unknown in outputs.findall("Unknown"):
        name = scalars[int(unknown.get("index")) - 1].get("name")
        deps = dependencies.get(name)
        if deps is not None:
            output_deps[unknown.get("index")] = [index[d] for d in deps]
            unknown.set("dependencies", " ".join(str(index[d]) for d in deps))
            if deps:
                unknown.set("dependenciesKind", " ".join("dependent" for _ in deps))
    # Every output is calculated: in Initialization Mode it depends on the inputs it depends on
    # within a step and on the parameters (FMI 2.0 section 2.2.8).
    initial = ET.SubElement(structure, "InitialUnknowns")
    for unknown in outputs.findall("Unknown"):
        deps = sorted(set(output_deps.get(unknown.get("index"), [])) | set(parameters))
        ET.SubElement(initial, "Unknown", {"index": unknown.get("index"), "dependencies": " ".join(map(str, deps))})
    used = sorted({units[sv.get("name")] for sv in scalars if sv.get("name") in units})
    if used:
        definitions = ET.Element("UnitDefinitions")
        for unit in used:
            element = ET.SubElement(definitions, "Unit", {"name": unit})
            if UNIT_DEFINITIONS[unit]:
                ET.SubElement(element, "BaseUnit", {k: str(v) for k, v in UNIT_DEFINITIONS[unit].items()})
        # The schema's order: CoSimulation, UnitDefinitions, TypeDefinitions, LogCategories, ...
        position = list(root).index(root.find("CoSimulation")) + 1
        root.insert(position, definitions)
        for sv in scalars:
            real = sv.find("Real")
            if real is not None and sv.get("name") in units:
                real.set("unit", units[sv.get("name")])
    for sv in scalars:
        real = sv.find("Real")
        if real is not None and real.get("start") is not None and starts and sv.get("name") in starts:
            real.set("start", repr(float(starts[sv.get("name")])))
    ET.indent(root)
    entries["modelDescription.xml"] = ET.tostring(root, encoding="utf-8", xml_declaration=True)
    with zipfile.ZipFile(fmu, "w", zipfile.ZIP_DEFLATED) as zout:
        for name, data in entries.items():
            zout.writestr(name, data)


def compiler() -> str | None:
    """The C compiler for the units' native layer: ``$CC``, else ``cc`` or ``gcc`` on the PATH."""
    return os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc")


def _python_library() -> tuple[str, str]:
    """The absolute path and the file name of this Python's shared library ("", "" if it has none)."""
    if not sysconfig.get_config_var("Py_ENABLE_SHARED"):
        return "", ""
    name = sysconfig.get_config_var("INSTSONAME") or sysconfig.get_config_var("LDLIBRARY") or ""
    folder = sysconfig.get_config_var("LIBDIR") or ""
    return (str(pathlib.Path(folder) / name) if folder and name else name), name


def _c_string(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


def compile_native(out: pathlib.Path, model_identifier: str, module: str, guid: str) -> list[pathlib.Path]:
    """Compile the C layer of one unit into ``out`` (the loader and the layer it opens).

    Raises
    ------
    BuildError
        When there is no compiler, no Python shared library, or the compiler fails.
    """
    cc = compiler()
    if cc is None:
        raise BuildError("no C compiler (cc, gcc or $CC) to build the units' native layer")
    library, _ = _python_library()
    if not library:
        raise BuildError(f"this Python ({sys.executable}) has no shared library for a C host to load")
    include = sysconfig.get_paths()["include"]
    impl = f"{model_identifier}_impl.so"
    loader = out / f"{model_identifier}.so"
    version = f"{sys.version_info[0]}.{sys.version_info[1]}"
    commands = [
        [
            cc,
            "-shared",
            "-fPIC",
            "-O2",
            "-o",
            str(out / impl),
            str(NATIVE / "irb140_fmi2.c"),
            f"-I{include}",
            f"-I{NATIVE}",
            f"-DIRB140_GUID={_c_string(guid)}",
            f"-DIRB140_MODULE={_c_string(module)}",
            f"-DIRB140_CLASS={_c_string(model_identifier)}",
            f"-DIRB140_PYTHON_HOME={_c_string(sys.base_prefix)}",
        ],
        [
            cc,
            "-shared",
            "-fPIC",
            "-O2",
            "-o",
            str(loader),
            str(NATIVE / "irb140_fmi2_loader.c"),
            f"-I{NATIVE}",
            f"-DIRB140_IMPL={_c_string(impl)}",
            f"-DIRB140_PYTHON_VERSION={_c_string(version)}",
            f"-DIRB140_PYTHON_EXECUTABLE={_c_string(sys.executable)}",
            "-ldl",
            "-lpthread",
        ],
    ]
    for command in commands:
        done = subprocess.run(command, capture_output=True, text=True)
        if done.returncode != 0:
            raise BuildError(f"compiling the native layer of {model_identifier} failed: {done.stderr.strip()[:500]}")
    return [loader, out / impl]


def _install_native(fmu: pathlib.Path, info: dict) -> str:
    """Replace the FMU's Linux binary by the compiled C layer; returns what the FMU carries."""
    if sys.platform != "linux":
        return "pythonfmu (the C layer is built on Linux only)"
    with zipfile.ZipFile(fmu) as zin:
        entries = {item.filename: zin.read(item.filename) for item in zin.infolist()}
    root = ET.fromstring(entries["modelDescription.xml"])
    identifier = root.find("CoSimulation").get("modelIdentifier")
    module = entries["resources/slavemodule.txt"].decode().strip()
    with tempfile.TemporaryDirectory(prefix="irb140_native_") as tmp:
        try:
            built = compile_native(pathlib.Path(tmp), identifier, module, root.get("guid"))
        except BuildError as err:
            log.warning("%s: keeping pythonfmu's binary, which runs in Python hosts only (%s)", fmu.name, err)
            return f"pythonfmu ({err})"
        for file in built:
            entries[f"binaries/linux64/{file.name}"] = file.read_bytes()
    entries[f"resources/{BUILD_INFO}"] = json.dumps(info | {"native_layer": "irb140"}, indent=2).encode()
    with zipfile.ZipFile(fmu, "w", zipfile.ZIP_DEFLATED) as zout:
        for name, data in entries.items():
            zout.writestr(name, data)
    return "irb140"


def _unit_class(script: pathlib.Path):
    import importlib.util

    from pythonfmu import Fmi2Slave

    # The unit script imports its support module from beside it, as inside the FMU; the folders are
    # on sys.path only while it loads.
    added = [folder for folder in (str(HERE), str(script.parent)) if folder not in sys.path]
    sys.path[:0] = added
    try:
        spec = importlib.util.spec_from_file_location(script.stem, script)
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
    finally:
        for folder in added:
            sys.path.remove(folder)
    classes = [
        c
        for c in vars(module).values()
        if isinstance(c, type) and issubclass(c, Fmi2Slave) and c.__module__ == module.__name__
    ]
    return classes[0]


def _python_unit(name: str, out_dir: pathlib.Path, info: dict) -> pathlib.Path:
    """Build one unit (a key of :data:`UNITS`) as pythonfmu does, with its completed model
    description and the build record ``info``, beside its final name in ``out_dir``
    (``.<name>.<pid>.part.fmu``): the part of a build that runs Python code, one unit at a time;
    :func:`_finish_unit` completes it."""
    from pythonfmu.builder import FmuBuilder

    script = HERE / UNITS[name]
    out_dir.mkdir(parents=True, exist_ok=True)
    # Built beside its final name and moved there at once: a process reading the folder (a study
    # worker checking that its FMUs are current) never sees a half-written FMU.
    dest = out_dir / f".{name}.{os.getpid()}.part.fmu"
    cls = _unit_class(script)
    try:
        with tempfile.TemporaryDirectory(prefix="irb140_fmu_") as tmp:
            record = pathlib.Path(tmp) / BUILD_INFO
            record.write_text(json.dumps(info, indent=2))
            library = pathlib.Path(tmp) / "irb140"
            shutil.copytree(PACKAGE_DIR, library, ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
            try:
                FmuBuilder.build_FMU(script, dest=dest, project_files=[library, SUPPORT, record])
            except Exception as err:  # pythonfmu raises bare exceptions
                raise BuildError(f"building {name}.fmu failed: {err}") from err
            # An instance with the build record (the controller's default gains): its start values, exact.
            unit = cls(instance_name="build", resources=tmp)
            starts = {var.name: getattr(unit, var.local_name) for var in unit.vars.values()}
        _complete_model_description(dest, getattr(cls, "output_dependencies", {}), unit.var_units, starts)
    except BaseException:
        dest.unlink(missing_ok=True)
        raise
    return dest


def _finish_unit(dest: pathlib.Path, final: pathlib.Path, info: dict) -> pathlib.Path:
    """Compile a built unit's C layer into it and move it to its final name (a compiler's work:
    several units' at once)."""
    try:
        _install_native(dest, info)
        os.replace(dest, final)
    finally:
        dest.unlink(missing_ok=True)
    return final


def build_all(out_dir: str | pathlib.Path, names=tuple(UNITS)) -> dict[str, pathlib.Path]:
    """Build every unit into ``out_dir``; returns ``{name: fmu path}``.

    The units' Python parts are built one after the other, their C layers compiled meanwhile, as
    many at once as there are cores.
    """
    out = pathlib.Path(out_dir)
    import site
    from concurrent.futures import ThreadPoolExecutor

    info = {
        "version": irb140.__version__,
        "digest": current_digest(),
        "build_digest": build_digest(),
        "site_packages": [p for p in site.getsitepackages() + [site.getusersitepackages()] if os.path.isdir(p)],
        "environment": environment(),
        "controller_defaults": default_controller_gains(),
    }
    with ThreadPoolExecutor(max_workers=os.cpu_count() or 1) as pool:  # leaving it waits for every compile
        futures = {
            name: pool.submit(_finish_unit, _python_unit(name, out, info), out / f"{name}.fmu", info) for name in names
        }
    return {name: future.result() for name, future in futures.items()}


def with_resource(fmu: pathlib.Path, name: str, data: bytes, dest: pathlib.Path) -> pathlib.Path:
    """A copy of an FMU at ``dest`` with one more file, ``resources/<name>`` (a scenario for a
    package's trajectory unit); the rest of the archive unchanged.

    Returns
    -------
    pathlib.Path
        ``dest``.
    """
    with zipfile.ZipFile(fmu) as zin, zipfile.ZipFile(dest, "w", zipfile.ZIP_DEFLATED) as zout:
        for item in zin.infolist():
            if item.filename != f"resources/{name}":
                zout.writestr(item, zin.read(item.filename))
        zout.writestr(f"resources/{name}", data)
    return dest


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
    """Reuse the FMUs in ``out_dir`` if current, else build them (one process at a time: the
    workers of a study on one machine share the folder)."""
    out = pathlib.Path(out_dir)
    if up_to_date(out):
        return {name: out / f"{name}.fmu" for name in UNITS}
    out.mkdir(parents=True, exist_ok=True)
    with _folder_lock(out / ".build.lock"):
        if up_to_date(out):  # another process built them while this one waited
            return {name: out / f"{name}.fmu" for name in UNITS}
        return build_all(out)


@contextlib.contextmanager
def _folder_lock(path: pathlib.Path):
    """An exclusive advisory lock on ``path`` (fcntl; no lock where fcntl does not exist)."""
    try:
        import fcntl
    except ImportError:  # pragma: no cover - Windows
        yield
        return
    with open(path, "a") as fh:
        fcntl.flock(fh, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(fh, fcntl.LOCK_UN)


# -- native units: the numeric core and the FMI layer, no Python --------------------------------

#: The native units' FMI layer (one library for the five units).
NATIVE_LAYER = NATIVE / "irb140_native.c"
#: The description a native unit reads at instantiation, in its resources.
NATIVE_DESCRIPTION = "irb140_native.txt"
NATIVE_GUID = "irb140_guid.txt"
NATIVE_RECORD = "irb140_native.json"
#: The trajectory unit's packed plan (little-endian doubles) and the scenario it was made from.
PLAN_FILE = "plan.bin"

#: Platform -> (binary suffix, compilers to try, flags). The core's symbols stay hidden: only the
#: FMI functions are exported, so two FMUs in one process never share a core symbol.
PLATFORMS = {
    "linux64": (".so", ("CC", "cc", "gcc"), ["-shared", "-fPIC", "-fvisibility=hidden", "-lm"]),
    "win64": (".dll", ("CC_WIN64", "x86_64-w64-mingw32-gcc"), ["-shared", "-static-libgcc"]),
}
#: The core's compiler flags, the same as setup.py's for the Python face (the lockstep of the two
#: flavours relies on the same code and the same arithmetic: no contraction into fused multiply-adds).
NATIVE_FLAGS = ["-std=c99", "-O3", "-fno-fast-math", "-ffp-contract=off"]


def core_sources() -> list[pathlib.Path]:
    """The numeric core's C sources and headers (``src/irb140/core``)."""
    return sorted((PACKAGE_DIR / "core").glob("*.[ch]"))


def native_digest() -> str:
    """Digest of what a native unit is built from: the core, the FMI layer, this builder."""
    files = core_sources() + [
        NATIVE_LAYER,
        NATIVE / "fmi2_types.h",
        NATIVE / "fmi2_resources.h",
        pathlib.Path(__file__),
    ]
    return source_digest(tuple(f.read_bytes() for f in files))


def native_compiler(platform: str) -> str | None:
    """The C compiler for ``platform`` (``$CC`` or cc/gcc for linux64 on Linux; ``$CC_WIN64`` or
    mingw-w64's x86_64-w64-mingw32-gcc for win64), or None."""
    if platform == "linux64" and sys.platform != "linux":
        return None
    for name in PLATFORMS[platform][1]:
        found = os.environ.get(name) if name.isupper() else shutil.which(name)
        if found:
            return found
    return None


def native_library(platform: str, cache: pathlib.Path) -> pathlib.Path:
    """The native layer compiled for ``platform`` (made once per digest, kept under ``cache``).

    Raises
    ------
    BuildError
        Without a compiler for the platform, or when it fails.
    """
    suffix, _, flags = PLATFORMS[platform]
    folder = cache / f"native-{native_digest()[:16]}" / platform
    library = folder / f"irb140_native{suffix}"
    if library.exists():
        return library
    cc = native_compiler(platform)
    if cc is None:
        raise BuildError(
            f"no C compiler for {platform} (for win64: mingw-w64's x86_64-w64-mingw32-gcc, "
            "Debian package gcc-mingw-w64-x86-64)"
        )
    folder.mkdir(parents=True, exist_ok=True)
    part = folder / f".{os.getpid()}{suffix}"
    sources = [str(NATIVE_LAYER)] + [str(f) for f in core_sources() if f.suffix == ".c"]
    command = [cc, *NATIVE_FLAGS, "-o", str(part), *sources, f"-I{PACKAGE_DIR / 'core'}", f"-I{NATIVE}", *flags]
    done = subprocess.run(command, capture_output=True, text=True)
    if done.returncode != 0:
        part.unlink(missing_ok=True)
        raise BuildError(f"compiling the native units for {platform} failed: {done.stderr.strip()[:800]}")
    os.replace(part, library)
    return library


def native_libraries(platforms: tuple[str, ...], cache: pathlib.Path) -> list[pathlib.Path]:
    """:func:`native_library` for several platforms, their compilers run at once."""
    from concurrent.futures import ThreadPoolExecutor

    if len(platforms) < 2:
        return [native_library(p, cache) for p in platforms]
    with ThreadPoolExecutor(len(platforms)) as pool:
        return list(pool.map(lambda p: native_library(p, cache), platforms))


def _hex_bits(value: float) -> str:
    import struct

    return struct.pack(">d", float(value)).hex()


def _start_text(sv: ET.Element) -> tuple[str, str]:
    """A variable's kind letter and start value as the native layer reads them."""
    for tag, letter in (("Real", "r"), ("Integer", "i"), ("Boolean", "b"), ("String", "s")):
        element = sv.find(tag)
        if element is None:
            continue
        start = element.get("start")
        if letter == "r":
            return letter, _hex_bits(float(start) if start is not None else 0.0)
        if letter == "i":
            return letter, str(int(start) if start is not None else 0)
        if letter == "b":
            return letter, "1" if (start or "false").lower() in ("true", "1") else "0"
        return letter, (start or "").encode("utf-8").hex() or "-"
    raise BuildError(f"variable {sv.get('name')} has no type")


def native_description(model_description: bytes, unit: str) -> tuple[bytes, str, str]:
    """The native flavour of a Python unit's model description: the same variables (names, value
    references, causality, variability, units, start values) and structure, a GUID of its own;
    and the unit description the native layer reads (:data:`NATIVE_DESCRIPTION`).

    Returns
    -------
    tuple
        ``(model description, description text, guid)``.
    """
    import uuid

    from irb140.model.parameters import COULOMB, VISCOUS, RobotParameters

    root = ET.fromstring(model_description)
    guid = "{" + str(uuid.uuid4()) + "}"
    root.set("guid", guid)
    root.set("generationTool", f"irb140-topp {irb140.__version__} native (numeric core {native_digest()[:12]})")
    cosim = root.find("CoSimulation")
    cosim.set("needsExecutionTool", "false")
    model = list(RobotParameters().dynamic_vector()) + list(COULOMB) + list(VISCOUS)
    lines = [f"unit {unit}", "model " + " ".join(_hex_bits(v) for v in model)]
    causalities = {"parameter": "p", "input": "i", "output": "o"}
    for sv in root.find("ModelVariables").findall("ScalarVariable"):
        causality = causalities.get(sv.get("causality"))
        if causality is None:
            raise BuildError(f"{unit}: variable {sv.get('name')} has causality {sv.get('causality')!r}")
        kind, start = _start_text(sv)
        lines.append(f"var {sv.get('valueReference')} {kind} {causality} {sv.get('name')} {start}")
    ET.indent(root)
    return ET.tostring(root, encoding="utf-8", xml_declaration=True), "\n".join(lines) + "\n", guid


def build_native_unit(
    name: str,
    python_fmu: pathlib.Path,
    out_dir: pathlib.Path,
    cache: pathlib.Path,
    scenario: str | None = None,
    plan: bytes | None = None,
    platforms: tuple[str, ...] | None = None,
) -> pathlib.Path:
    """Build the native flavour of one unit into ``out_dir/<name>.fmu`` from its Python FMU's model
    description: the core and the FMI layer for each platform (linux64 here, win64 where
    mingw-w64 is installed), and for the trajectory unit the plan packed at export with the
    scenario it was made from.

    Parameters
    ----------
    name : str
        A key of :data:`UNITS`.
    python_fmu : Path
        The Python unit (its model description is the native one's).
    out_dir, cache : Path
        Destination; where the compiled layer is kept.
    scenario : str, optional
        The trajectory unit's scenario (TOML text), with ``plan`` the packed plan
        (:attr:`irb140.control.motion.Segments.plan`).
    platforms : tuple of str, optional
        Which binaries; default every platform with a compiler here.

    Returns
    -------
    Path
        The FMU.

    Raises
    ------
    BuildError
        Without a compiler for a platform asked for, or a trajectory unit without its plan.
    """
    if name == "trajectory" and (scenario is None or plan is None):
        raise BuildError("the native trajectory unit plays a plan made at export: give the scenario and its plan")
    with zipfile.ZipFile(python_fmu) as z:
        description, text, guid = native_description(z.read("modelDescription.xml"), name)
    identifier = ET.fromstring(description).find("CoSimulation").get("modelIdentifier")
    chosen = platforms or tuple(p for p in PLATFORMS if native_compiler(p) is not None)
    if not chosen:
        raise BuildError("no C compiler for any platform of the native units")
    entries = {
        "modelDescription.xml": description,
        f"resources/{NATIVE_DESCRIPTION}": text.encode(),
        f"resources/{NATIVE_GUID}": guid.encode() + b"\n",
    }
    for platform, library in zip(chosen, native_libraries(chosen, cache)):
        entries[f"binaries/{platform}/{identifier}{PLATFORMS[platform][0]}"] = library.read_bytes()
    record = {"version": irb140.__version__, "native_digest": native_digest(), "platforms": list(chosen)}
    if name == "trajectory":
        import hashlib

        entries[f"resources/{PLAN_FILE}"] = plan
        entries["resources/scenario.toml"] = scenario.encode("utf-8")
        record["scenario_digest"] = hashlib.sha256(scenario.encode("utf-8")).hexdigest()
    entries[f"resources/{NATIVE_RECORD}"] = json.dumps(record, indent=2).encode()
    out_dir.mkdir(parents=True, exist_ok=True)
    final = out_dir / f"{name}.fmu"
    part = out_dir / f".{name}.{os.getpid()}.part.fmu"
    try:
        with zipfile.ZipFile(part, "w", zipfile.ZIP_DEFLATED) as zout:
            for entry, data in entries.items():
                zout.writestr(entry, data)
        os.replace(part, final)
    finally:
        part.unlink(missing_ok=True)
    return final


def native_record(fmu: str | pathlib.Path) -> dict | None:
    """The build record of a native unit, or None (not one, or unreadable)."""
    try:
        with zipfile.ZipFile(fmu) as z:
            return json.loads(z.read(f"resources/{NATIVE_RECORD}"))
    except (OSError, KeyError, zipfile.BadZipFile, ValueError):
        return None


def ensure_native(
    cache_dir: str | pathlib.Path, scenario: str | None = None, plan: bytes | None = None, names=tuple(UNITS)
) -> dict[str, pathlib.Path]:
    """The native units under ``cache_dir/native`` (built when missing or stale; the trajectory
    unit once per scenario, under ``native/trajectory-<digest>``), from the Python units in
    ``cache_dir`` (:func:`ensure_built`)."""
    import hashlib

    cache = pathlib.Path(cache_dir)
    python = ensure_built(cache)
    digest = native_digest()
    out: dict[str, pathlib.Path] = {}
    for name in names:
        if name == "trajectory":
            if scenario is None:
                continue
            key = hashlib.sha256(scenario.encode("utf-8")).hexdigest()
            folder = cache / "native" / f"trajectory-{key[:16]}"
        else:
            folder = cache / "native"
        fmu = folder / f"{name}.fmu"
        record = native_record(fmu)
        if record is None or record.get("native_digest") != digest:
            folder.mkdir(parents=True, exist_ok=True)
            with _folder_lock(folder / ".build.lock"):
                record = native_record(fmu)
                if record is None or record.get("native_digest") != digest:
                    build_native_unit(name, python[name], folder, cache, scenario, plan)
        out[name] = fmu
    return out
