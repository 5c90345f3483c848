"""The same study gives the same table on every backend: local processes, this process and a
Dask cluster; the FMU reaches each Dask worker once."""
import numpy as np
import pytest

from hydromech import study
from study_models import fails_for_heavy_masses, peak_and_time, x_peak

POINTS = study.grid({"m.m": np.linspace(1.0, 3.0, 5), "d.d": [1.0, 2.0, 4.0, 8.0]})   # 20
METRICS = {"x_peak": x_peak, ("peak", "t_peak"): peak_and_time,
           "x_final": fails_for_heavy_masses}
SIM = dict(stop_time=1.0, output=["x"], output_interval=1e-3)


def comparable(table):
    """The table without the wall times."""
    return [{k: v for k, v in r.items() if k != "elapsed_s"} for r in table]


def same(a, b):
    assert len(a) == len(b)
    for ra, rb in zip(comparable(a), comparable(b)):
        assert ra.keys() == rb.keys()
        for k in ra:
            va, vb = ra[k], rb[k]
            if isinstance(va, float) and np.isnan(va):
                assert isinstance(vb, float) and np.isnan(vb), k
            else:
                assert va == vb, (k, va, vb)


@pytest.fixture(scope="module")
def local_table(msd_fmu, tmp_path_factory):
    out = tmp_path_factory.mktemp("local") / "local.csv"
    return study.run(msd_fmu, POINTS, METRICS, **SIM, backend="local", workers=2, out=out)


def test_a_twenty_point_study_on_the_local_pool_records_every_point(local_table):
    assert len(local_table) == 20
    assert [r["key"] for r in local_table] == [study.point_key(p) for p in POINTS]
    ok = local_table.ok
    assert len(ok) == 16 and len(local_table.failed) == 4        # m = 3.0 kg: x_final raises
    # a free response from x0 = 0.01 m never exceeds x0; x_peak and the pair agree
    np.testing.assert_array_equal(local_table["x_peak"], local_table["peak"])
    assert np.all(local_table["x_peak"] == 0.01)


def test_serial_and_local_pool_give_identical_tables(local_table, msd_fmu):
    same(study.run(msd_fmu, POINTS, METRICS, **SIM, backend="serial"), local_table)


@pytest.mark.slow
def test_dask_local_cluster_gives_the_local_pool_table_and_ships_the_fmu_once(
        local_table, msd_fmu, tmp_path):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        table = study.run(msd_fmu, POINTS, METRICS, **SIM, backend=client,
                          out=tmp_path / "dask.csv")
        prepared = client.run(_prepared_fmus)
    same(table, local_table)
    # every worker received the FMU exactly once, for all the runs it did
    assert sorted(prepared.values()) == [1, 1]
    # the CSV file holds the same rows (in completion order)
    written = study.load(tmp_path / "dask.csv", metrics=table.metrics)
    same(sorted(written, key=lambda r: r["key"]), sorted(table, key=lambda r: r["key"]))


def _prepared_fmus():
    from hydromech.study import runner
    return len(runner._PREPARED)
