"""A user's aircraft folder may not make JSBSim write files, open sockets or load other aircraft; a flight's size is checked first.

Each aircraft here is the bundled J3Cub copied into ``tmp_path`` (as ``MyCub/MyCub.xml``) with one element
added. Every refusal comes before JSBSim loads the model, so none of these tests flies.
"""

from __future__ import annotations

import math
import os
import shutil
import socket
from pathlib import Path

import pytest
from cli_checks import one_line_error as _one_line_error

from acvf_design.commands.cli import main
from acvf_design.errors import ParameterError
from acvf_design.sixdof import aircraft as aircraft_module
from acvf_design.sixdof.aircraft import include_candidates, open_fdm, output_count, resolve_aircraft, root_dir
from acvf_design.sixdof.guided_flight import FlightSetup
from acvf_design.sweep.compute import FLY_DEFAULTS, fly_case

CONTROLS = "Conventional Controls.xml"




def _fly(capsys, *argv: str) -> tuple[int, str]:
    rc = main(["fly", *argv])
    return rc, capsys.readouterr().err


@pytest.fixture
def cub(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """The bundled J3Cub as a user's folder ``tmp_path/air/MyCub``, with the working directory in ``tmp_path``."""
    folder = tmp_path / "air" / "MyCub"
    shutil.copytree(Path(root_dir()) / "aircraft" / "J3Cub", folder)
    (folder / "J3Cub.xml").rename(folder / "MyCub.xml")
    monkeypatch.chdir(tmp_path)
    return folder


def _add(path: Path, text: str, before: str) -> None:
    """Insert ``text`` before the last ``before`` of the file at ``path``."""
    body = path.read_text()
    i = body.rindex(before)
    path.write_text(body[:i] + text + "\n" + body[i:])


def _created(tmp_path: Path, name: str) -> list[Path]:
    return [p for root in {tmp_path, Path.cwd(), Path(root_dir())} for p in root.rglob(name)]


def test_the_copied_cub_is_clean_and_loads_with_no_outputs(cub):
    # its flight-control components' <output>fcs/...</output> ports are not output directives
    assert resolve_aircraft(str(cub)) == ("MyCub", str(cub.parent.resolve()))
    assert output_count(open_fdm(str(cub))) == 0


def test_an_output_file_in_the_aircraft_xml_is_refused_and_nothing_is_written(cub, tmp_path, capsys):
    csv = tmp_path / "leak_main.csv"
    _add(cub / "MyCub.xml", f'<output name="{csv}" type="CSV" rate="10"><property>position/h-sl-ft</property></output>', "</fdm_config>")
    rc, err = _fly(capsys, "--aircraft", str(cub), "--duration", "2", "--json")
    line = _one_line_error(rc, err)
    assert f'<output name="{csv}" type="CSV" rate="10"> in MyCub/MyCub.xml (line ' in line
    assert "would make JSBSim write files or open sockets; remove it" in line
    assert not _created(tmp_path, "leak_main*.csv")


def test_an_output_in_an_included_system_file_is_refused(cub, tmp_path, capsys):
    _add(cub / "Systems" / CONTROLS, '<output name="leak_sys.csv" type="TABULAR" rate="1"/>', "</system>")
    rc, err = _fly(capsys, "--aircraft", str(cub), "--duration", "2")
    line = _one_line_error(rc, err)
    assert f'<output name="leak_sys.csv" type="TABULAR" rate="1"> in MyCub/Systems/{CONTROLS} (line ' in line
    assert not _created(tmp_path, "leak_sys*.csv")


def test_a_socket_output_is_refused_and_nothing_connects(cub, capsys):
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as server:
        server.bind(("127.0.0.1", 0))
        server.listen(4)
        server.setblocking(False)
        port = server.getsockname()[1]
        _add(cub / "MyCub.xml", f'<output name="127.0.0.1" type="SOCKET" protocol="TCP" port="{port}" rate="20"/>', "</fdm_config>")
        rc, err = _fly(capsys, "--aircraft", str(cub), "--duration", "2")
        line = _one_line_error(rc, err)
        assert f'type="SOCKET" protocol="TCP" port="{port}"' in line and "MyCub/MyCub.xml" in line
        with pytest.raises(BlockingIOError):  # nobody connected
            server.accept()


@pytest.mark.parametrize(
    "element, named",
    [
        ('<output file="directives"/>', '<output file="directives">'),
        ('<input port="15137"/>', '<input port="15137"> in MyCub/MyCub.xml'),
        ('<child name="J3Cub"><location unit="IN"><x>0</x><y>0</y><z>0</z></location></child>', '<child name="J3Cub">'),
    ],
)
def test_other_directives_are_refused(cub, capsys, element, named):
    (cub / "directives.xml").write_text('<output name="leak_directive.csv" type="CSV"/>')
    _add(cub / "MyCub.xml", element, "</fdm_config>")
    rc, err = _fly(capsys, "--aircraft", str(cub), "--duration", "2")
    assert named in _one_line_error(rc, err)


def test_an_included_file_pulled_in_by_an_engine_is_read(cub, capsys):
    _add(cub / "Engines" / "CM7445 MCCauley.xml", '<output name="leak_engine.csv" type="CSV"/>', "</propeller>")
    rc, err = _fly(capsys, "--aircraft", str(cub), "--duration", "2")
    assert "in MyCub/Engines/CM7445 MCCauley.xml (line " in _one_line_error(rc, err)


@pytest.mark.parametrize(
    "prologue",
    [
        '<!DOCTYPE fdm_config [<!ENTITY leak SYSTEM "/etc/hostname">]>',
        "<!DOCTYPE fdm_config [<!ENTITY a \"aaaaaaaaaa\"><!ENTITY b \"&a;&a;&a;&a;&a;&a;&a;&a;&a;&a;\">]>",
    ],
)
def test_a_document_type_is_refused(cub, capsys, prologue):
    xml = cub / "MyCub.xml"
    body = xml.read_text()
    xml.write_text(body.replace("<fdm_config", prologue + "\n<fdm_config", 1))
    rc, err = _fly(capsys, "--aircraft", str(cub), "--duration", "2")
    assert "<!DOCTYPE fdm_config> in MyCub/MyCub.xml (line 4) declares a document type" in _one_line_error(rc, err)


def test_a_malformed_aircraft_xml_is_one_line(cub, capsys):
    _add(cub / "MyCub.xml", "<broken>", "</fdm_config>")
    rc, err = _fly(capsys, "--aircraft", str(cub), "--duration", "2")
    assert "is not well-formed XML (line " in _one_line_error(rc, err)


def test_an_output_that_slips_past_the_scan_is_refused_before_jsbsim_opens_it(cub, tmp_path, monkeypatch):
    csv = tmp_path / "leak_slipped.csv"
    _add(cub / "MyCub.xml", f'<output name="{csv}" type="CSV" rate="10"/>', "</fdm_config>")
    monkeypatch.setattr(aircraft_module, "scan_aircraft_folder", lambda *args, **kwargs: 0)
    with pytest.raises(ParameterError, match=r"JSBSim set up 1 output\(s\) from it .*leak_slipped.csv"):
        open_fdm(str(cub))
    assert not _created(tmp_path, "leak_slipped*.csv")


def test_a_bundled_models_own_output_goes_to_the_null_device():
    # c172x declares a CSV output that JSBSim would write into its own data folder
    fdm = open_fdm("c172x")
    assert output_count(fdm) == 1
    assert fdm.get_output_filename(0) == os.devnull


def test_other_bundled_models_that_listen_on_a_port_are_refused():
    with pytest.raises(ParameterError, match=r'<input port="5137"> in 737/737.xml .* listen on a socket'):
        resolve_aircraft("737")


def test_includes_are_looked_for_where_jsbsim_looks(tmp_path):
    folder, engines, systems = tmp_path / "A", tmp_path / "eng", tmp_path / "sys"
    assert include_candidates("GNC", "system", folder, engines, systems) == [folder / "GNC.xml", folder / "Systems/GNC.xml", systems / "GNC.xml"]
    assert include_candidates("/abs/x.xml", "system", folder, engines, systems) == [Path("/abs/x.xml")]


# ---------------------------------------------------------------------------------------------------------
# the flight's size and the figure, before any work


@pytest.mark.parametrize("duration", ["1e9", "1e5"])
def test_a_flight_above_the_step_limit_is_refused_first(capsys, duration):
    rc, err = _fly(capsys, "--duration", duration)
    line = _one_line_error(rc, err)
    assert f"a flight of {float(duration):g} s:" in line and "above the limit of 1000000 steps" in line and "--max-steps N" in line


@pytest.mark.parametrize(
    "duration, says",
    [(d, "a positive, finite number of seconds") for d in ("nan", "inf", "-inf", "0", "-5")] + [("0.001", "shorter than one guidance step")],
)
def test_a_duration_that_is_not_a_flight_is_one_line(capsys, duration, says):
    rc, err = _fly(capsys, "--duration", duration)
    assert says in _one_line_error(rc, err)


def test_max_steps_and_the_environment_raise_the_limit(monkeypatch):
    with pytest.raises(ParameterError, match="above the limit of 1000000 steps"):
        FlightSetup(duration=2e4)
    assert FlightSetup(duration=2e4, max_steps=3_000_000).to_dict()["max_steps"] == 3_000_000
    assert "max_steps" not in FlightSetup().to_dict()  # the set-up a report shows is unchanged
    monkeypatch.setenv("ACVF_MAX_STEPS", "3000000")
    assert FlightSetup(duration=2e4).duration == 2e4
    with pytest.raises(ParameterError, match="above the limit of 10 steps"):
        FlightSetup(duration=1.0, max_steps=10)


def test_a_sweep_fly_case_above_the_limit_is_its_result_not_a_crash():
    f = {**FLY_DEFAULTS, "airspeed": 25.0, "scale": 1.0, "duration": 1e9}
    spec = {"fly": f, "wind_speed": 0.0, "wind_direction_deg": 0.0, "path": "0*x", "law": "proposed", "params": {}, "compute": ["fly"]}
    entry = fly_case(spec, (0.0, -20.0, 0.0))
    assert entry["status"].startswith("ParameterError: a flight of 1e+09 s:")
    assert entry["sixdof_peak_bank_deg"] is None


@pytest.mark.parametrize("target", ["/proc/acvf-x.png", "{tmp}/file.txt/fig.png", "{tmp}", "{tmp}/fig.txt"])
def test_an_unwritable_plot_is_refused_before_the_flight(capsys, tmp_path, target):
    (tmp_path / "file.txt").write_text("")
    rc, err = _fly(capsys, "--duration", "1e9", "--plot", target.format(tmp=tmp_path))
    line = _one_line_error(rc, err)
    assert "--plot" in line and "a flight of" not in line  # refused before the flight's own checks


def test_the_step_estimate_is_the_flights_size():
    with pytest.raises(ParameterError) as info:
        FlightSetup(duration=1e5)
    # 1e5 s at JSBSim's 100 Hz and the kinematic 0.01 s step: 1e7 steps each
    assert "1e+07 JSBSim steps at 100 Hz and 1e+07 kinematic RK4 steps" in str(info.value)
    assert math.isfinite(FlightSetup(duration=60.0).duration)
