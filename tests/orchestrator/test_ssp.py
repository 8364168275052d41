"""SSP 1.0 packages: schema validity, a lossless round trip, and clear errors for what cannot be read."""

from __future__ import annotations

import copy
import pathlib
import zipfile

import pytest
from fmpy import read_model_description
from fmpy.ssp.ssd import read_ssd

from irb140.cosim import SimOptions, build_system
from irb140.planning.plans import plan
from irb140.scenario import SHIPPED, load_scenario
from irb140_orchestrator import read_ssp, run, system_from_dict, write_ssp
from irb140_orchestrator.errors import SystemError_
from irb140_orchestrator.ssp import SSD_NAME, validate_ssd

SCENARIO = SHIPPED / "thesis" / "sl-s.toml"


@pytest.fixture(scope="module")
def system_data(fmu_dir):
    planned = plan(load_scenario(SCENARIO))
    fmus = {n: fmu_dir / f"{n}.fmu" for n in ("plant", "trajectory", "controller", "pd_controller", "sensor")}
    options = SimOptions(mode="jacobi", overrides=(("sensor", "noise_q", "1e-4"), ("plant", "payload", "3")))
    return build_system(SCENARIO.read_text(), planned, fmus, options)


@pytest.fixture(scope="module")
def package(system_data, tmp_path_factory):
    out = tmp_path_factory.mktemp("ssp") / "sl-s.ssp"
    return write_ssp(system_from_dict(system_data), out, "sl-s", "test package", "tests")


def test_the_package_is_valid_ssp_1_0_as_fmpy_reads_it(package, system_data):
    ssd = read_ssd(str(package), validate=True)  # fmpy's reader, validating against its XSDs
    assert ssd.version == "1.0" and ssd.name == "sl_s"  # an identifier: OMSimulator takes no other
    assert read_ssp(package, package.parent / "read").name == "sl-s"  # the name as given, kept
    components = {c.name: c for c in ssd.system.elements}
    assert (
        set(components) == {u["name"] for u in system_data["units"]} == {"trajectory", "controller", "plant", "sensor"}
    )
    for unit in system_data["units"]:
        md = read_model_description(unit["fmu"])
        expected = {
            (v.name, v.causality)
            for v in md.modelVariables
            if v.causality in ("input", "output", "parameter") and (v.type != "String" or v.name in unit["parameters"])
        }  # a String nobody sets: left out
        comp = components[unit["name"]]
        assert {(c.name, c.kind) for c in comp.connectors} == expected
        assert comp.source == f"resources/{pathlib.Path(unit['fmu']).name}"
        sets = [s for b in comp.parameterBindings for s in b.parameterValues]
        if unit["parameters"]:
            assert len(comp.parameterBindings) == 1 and len(sets) == 1  # libcosim applies the first set only
            assert {p.name for p in sets[0].parameters} == set(unit["parameters"])
        else:
            assert not sets
    wired = {f"{c.startElement}.{c.startConnector} -> {c.endElement}.{c.endConnector}" for c in ssd.system.connections}
    assert wired == set(system_data["connections"])
    assert {u.name for u in ssd.units} >= {"rad", "rad/s", "rad/s2", "N.m"}
    with zipfile.ZipFile(package) as zf:
        names = set(zf.namelist())
    assert names == {SSD_NAME} | {f"resources/{pathlib.Path(u['fmu']).name}" for u in system_data["units"]}


def test_the_experiment_and_step_are_where_tools_look_for_them(package):
    from lxml import etree

    with zipfile.ZipFile(package) as zf:
        root = etree.fromstring(zf.read(SSD_NAME))
    ns = {
        "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
        "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
        "osp": "http://opensimulationplatform.com/SSP/OSPAnnotations",
    }
    experiment = root.find("ssd:DefaultExperiment", ns)
    assert float(experiment.get("startTime")) == 0.0 and float(experiment.get("stopTime")) > 1.0
    algorithm = experiment.find(
        "ssd:Annotations/ssc:Annotation[@type='com.opensimulationplatform']/osp:Algorithm/osp:FixedStepAlgorithm", ns
    )
    assert float(algorithm.get("baseStepSize")) == 0.004


def test_a_package_reads_back_into_the_same_system(package, system_data, tmp_path):
    back = read_ssp(package, tmp_path)
    assert back.name == "sl-s" and back.description == "test package"
    original, read = system_from_dict(system_data), system_from_dict(back.system)
    assert [u.name for u in read.units] == [u.name for u in original.units]
    for a, b in zip(original.units, read.units):
        assert b.parameters == a.parameters  # the same values, bit for bit
        assert [type(v) for v in b.parameters.values()] == [type(v) for v in a.parameters.values()]
        assert b.fmu.read_bytes() == a.fmu.read_bytes()
    assert read.connections == original.connections
    assert (
        (read.step, read.stop_time, read.mode)
        == (original.step, original.stop_time, original.mode)
        == (0.004, original.stop_time, "jacobi")
    )
    assert read.stop_when == original.stop_when and read.guards == original.guards
    # The scenario text, newlines and quotes included, survives the XML attribute.
    assert back.system["units"][0]["parameters"]["scenario"] == SCENARIO.read_text()


def test_a_read_package_runs_like_its_description(package, system_data, tmp_path):
    data = copy.deepcopy(system_data)
    data["stop_time"] = 0.1
    direct = run(system_from_dict(data), engine="direct")
    back = read_ssp(package, tmp_path).system
    back["stop_time"] = 0.1
    assert run(system_from_dict(back), engine="direct").rows == direct.rows


def test_the_validator_rejects_an_ssd_that_breaks_the_schema(package):
    with zipfile.ZipFile(package) as zf:
        text = zf.read(SSD_NAME).decode()
    validate_ssd(text.encode())
    broken = text.replace('kind="input"', 'kind="sideways"', 1)
    with pytest.raises(SystemError_, match=r"line \d+: not valid SSP 1.0 .*sideways"):
        validate_ssd(broken.encode())
    with pytest.raises(SystemError_, match="not well-formed XML"):
        validate_ssd(text[:200].encode())


def _repack(package: pathlib.Path, out: pathlib.Path, edit) -> pathlib.Path:
    with zipfile.ZipFile(package) as src, zipfile.ZipFile(out, "w") as dst:
        for item in src.infolist():
            data = src.read(item)
            dst.writestr(item, edit(data.decode()).encode() if item.filename == SSD_NAME else data)
    return out


@pytest.mark.parametrize(
    "make, needle",
    [
        (lambda p, d: d / "missing.ssp", "file not found"),
        (lambda p, d: (d / "x.ssp").write_text("not a zip") and d / "x.ssp", "not a zip archive"),
        (lambda p, d: zipfile.ZipFile(d / "e.ssp", "w").close() or d / "e.ssp", "no SystemStructure.ssd inside"),
        (
            lambda p, d: _repack(p, d / "v.ssp", lambda t: t.replace('version="1.0" name="sl_s"', 'name="sl_s"')),
            "not valid SSP 1.0",
        ),
        (
            lambda p, d: _repack(
                p,
                d / "t.ssp",
                lambda t: t.replace(
                    'endElement="plant" endConnector="tau1" />',
                    'endElement="plant" endConnector="tau1"><ssc:LinearTransformation factor="2" /></ssd:Connection>',
                    1,
                ),
            ),
            "transformations on connections are not supported",
        ),
        (
            lambda p, d: _repack(p, d / "s.ssp", lambda t: t.replace('startTime="0.0"', 'startTime="1.5"')),
            "startTime = '1.5': this master starts at 0",
        ),
    ],
)
def test_packages_that_cannot_be_read_get_a_one_line_error(package, tmp_path, make, needle):
    path = make(package, tmp_path)
    with pytest.raises(SystemError_, match=needle) as info:
        read_ssp(path, tmp_path / "x")
    assert "\n" not in str(info.value)


def test_a_value_ssp_cannot_hold_is_refused_when_writing(system_data, tmp_path):
    data = copy.deepcopy(system_data)
    data["units"][2]["parameters"]["q0_1"] = float("nan")
    with pytest.raises(SystemError_, match=r"units.plant.parameters.q0_1 = nan: an SSP parameter must be finite"):
        write_ssp(system_from_dict(data), tmp_path / "bad.ssp", "bad")
    assert not (tmp_path / "bad.ssp").exists()
