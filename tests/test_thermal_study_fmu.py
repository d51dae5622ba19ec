"""The thermal study on the thermal FMUs: the strut points against the thermal closed form, a drive's warming
(the BPR damper) and a drive the FMU stops (the sealed FAV lifts its body as its gas warms), its files.

Strut points: K = -F_dyn/x of the linearized thermal strut, stepped sine at 1024 steps a period, against
K(s) of ``closed_forms.thermal`` (Eq. 16 / 24 with gamma -> n(s) = (1 + gamma s tau) / (1 + s tau) per chamber).
"""
from __future__ import annotations

import numpy as np
import pytest

from airsusp_fmu.closed_forms import thermal as thermal_forms
from airsusp_fmu.host.tables import read_sidecar
from airsusp_fmu.thermal import (DriveSpec, ThermalFMUError, fmu_stiffness_points, stiffness_spectrum, warm_drive,
                                 write_study)
from airsusp_fmu.thermal.drift import drift_rows
from airsusp_fmu.thermal.study import ThermalStudy

from fmu_kinds import fmu_of

pytestmark = pytest.mark.fmu


@pytest.mark.parametrize("kind, frequencies", [("python", [0.003]), ("native", [0.003, 0.03, 1.0])])
def test_strut_points_are_the_thermal_closed_form(fmu_paths, fmu_dir, kind, frequencies):
    fmu_of(fmu_paths, kind, "BPRStrut")                      # skips without a native build
    s = fmu_stiffness_points(stiffness_spectrum(n=11), frequencies, fmu_dir=fmu_dir, kind=kind)
    for arch, p in s.points.items():
        # the sweep's road interpolation leaves about (pi / 1024)^2 = 1e-5; measured 1.8e-5 at most (native)
        assert np.max(p.relative_error) < 5e-5, (arch, p.relative_error)
        # and the points are not the isentropic Eq. 16 / 24: at 0.003 Hz the spring is nearly isothermal
        assert abs(p.measured[0]) < 0.8 * abs(s.strut[arch][-1])


@pytest.fixture(scope="module")
def drive(fmu_paths, fmu_dir):
    fmu_of(fmu_paths, "native", "BPRQuarterCar2")
    spec = DriveSpec(duration=20.0)
    return spec, warm_drive(spec, fmu_dir=fmu_dir, kind="native", jobs=1)


def test_the_drive_warms_the_bpr_damper_and_not_its_spring(drive):
    _, runs = drive
    bpr = runs["BPR"]
    assert not bpr.stopped and bpr.time[-1] == pytest.approx(20.0)
    warm = bpr.warming()
    # class C at 20 m/s dissipates about 110 W in the by-pass; the damper's walls take h_w A_w = 0.78 W/K
    # with tau_D = 8.8 s: after 16-20 s the damper gas is > 100 K warmer, the spring S within 2 K of T0
    assert warm["DA"] > 100.0 and warm["DB"] > 100.0 and abs(warm["S"]) < 2.0
    assert 80.0 < bpr.dissipation_power() < 150.0
    assert np.all(np.diff(bpr.columns["E_diss"]) > 0)


def test_a_stopped_drive_is_kept_with_its_reason(drive, tmp_path):
    spec, runs = drive
    fav = runs["FAV"]
    # the sealed FAV's gas warms at fixed mass, the body rises until the spring's stroke passes h_S
    assert "stroke" in fav.stopped and "h_S" in fav.stopped
    assert fav.time[-1] < spec.duration
    assert fav.warmed_temperature() == fav.balance_temperature() > fav.T0
    study = ThermalStudy(stiffness_spectrum(n=11), spec, runs,
                         drift_rows({a: r.warmed_temperature() for a, r in runs.items()}))
    write_study(study, tmp_path)
    side = read_sidecar(tmp_path / "thermal_drive.csv")
    assert side["study"]["runs"]["FAV"]["stopped"] == fav.stopped
    table = np.genfromtxt(tmp_path / "thermal_drive.csv", delimiter=",", names=True)
    assert len(table) == len(runs["BPR"].time) and np.isnan(table["FAV_T_A"][-1])
    assert "the FMU stopped the drive" in (tmp_path / "thermal.md").read_text()


def test_a_drive_on_a_model_without_heat_is_refused(fmu_dir):
    with pytest.raises(ThermalFMUError, match="no thermal"):
        warm_drive(DriveSpec(duration=5.0), fmu_dir=fmu_dir, kind="python", models={"BPR": "PassiveQuarterCar"},
                   jobs=1)


@pytest.mark.parametrize("name, output", [("BPRQuarterCar", "z"), ("FAVStrut", "F_dyn"), ("BPRQuarterCar2", "F_tyre")])
def test_a_sweep_with_heat_is_compared_with_the_closed_form_with_heat(fmu_paths, fmu_dir, name, output):
    # a linearized sweep with thermal = true is measured against closed_forms.thermal (z/u = K / (M s^2 + K), K the
    # strut's with n(s) = (1 + gamma s tau) / (1 + s tau) per chamber; F_tyre/u = K_t (1 - Z_u/U)), not against the
    # isentropic Eq. 27 / 24, which it leaves by 3e-4 to 1e-3; the deviation stays under the error estimate
    from airsusp_fmu import sweep
    from airsusp_fmu.export.native import native_path
    fmu_of(fmu_paths, "native", name)
    f = np.array([0.5 if output == "F_tyre" else 0.1, 1.0, 5.0])   # F_tyre at 0.1 Hz nearly cancels k_t u: coarse
    r = sweep(native_path(fmu_dir, name), f, output=output, start_values={"thermal": True}, jobs=1, tol=1e-8)
    closed = r.sign * {"z": thermal_forms.transmissibility, "F_dyn": thermal_forms.dynamic_stiffness,
                       "F_tyre": lambda p, w: (p.k_t + 1j * w * p.c_t) * (1 - thermal_forms.wheel_transmissibility(p, w))
                       }[output](r.params, 2 * np.pi * f)
    assert r.params.thermal and np.array_equal(r.analytic, closed)
    err = np.abs(r.response - closed) / np.abs(closed)
    assert np.all(err <= r.error_estimate) and np.all(err < 1e-4), (err, r.error_estimate)
    from airsusp_fmu.closed_forms import one_mass
    if output != "F_tyre":   # the isentropic closed form is another model: the sweep is ten times farther from it
        isentropic = r.sign * {"z": one_mass.transmissibility, "F_dyn": one_mass.dynamic_stiffness}[output](
            r.params, 2 * np.pi * f)
        assert np.max(np.abs(r.response - isentropic) / np.abs(isentropic)) > 10 * np.max(err)
