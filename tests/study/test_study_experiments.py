"""Experiments: study variables that shape a run, and points that need no time simulation."""
import numpy as np

from hydromech import study
from study_models import natural_frequency, no_simulation, step_force


def test_study_variables_shape_the_input_and_fmu_parameters_reach_the_fmu(msd_fmu):
    # a constant force F0 [N] (a study variable) on the spring c = 800 N/m, damped by d.d (an
    # FMU parameter) = 40 N s/m: released from x0 = 0.01 m, the mass settles at F0 / c
    points = study.grid({"F0": [0.0, 8.0], "t_end": [20.0], "d.d": [40.0]})
    table = study.run(msd_fmu, points, {"x_end": lambda r: r["x"][-1]}, experiment=step_force,
                      output=["x"], output_interval=1e-2, backend="serial")
    np.testing.assert_allclose(table["x_end"], [0.0, 8.0 / 800.0], atol=1e-6)


def test_a_study_without_simulation_linearises_each_point(msd_fmu):
    # the experiment asks for no time simulation; the metric linearises the FMU at the point:
    # f_n = sqrt(c / m) / (2 pi), with little damping (d = 0.1 N s/m)
    points = study.grid({"m.m": [1.0, 2.0], "k.c": [400.0, 800.0], "d.d": [0.1]})
    table = study.run(msd_fmu, points, {"f_n": natural_frequency}, experiment=no_simulation,
                      workers=2)
    expected = [np.sqrt(p["k.c"] / p["m.m"]) / (2 * np.pi) for p in points]
    np.testing.assert_allclose(table["f_n"], expected, rtol=1e-6)
