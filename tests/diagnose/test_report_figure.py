"""The diagnosis report draws on a Figure of its own: the user's matplotlib backend and pyplot's
open figures stay as they were, headless or not, and pyplot is never imported by it."""
import os
import subprocess
import sys
import textwrap

FAKE = textwrap.dedent('''
    import types
    import numpy as np

    def fake_diagnosis():
        """The fields plot_diagnosis and write_report read, for two channels."""
        t = np.arange(0.0, 2.0, 1e-3)
        rec = np.column_stack([np.sin(2 * np.pi * 3 * t), np.cos(2 * np.pi * 5 * t)])
        nrmse = {"x": 0.2, "p": 0.3}
        loc = types.SimpleNamespace(channel="x", where=[(0.5, 0.7)])
        d = types.SimpleNamespace(
            channels=["x", "p"], times=t, recorded=rec, nominal=1.1 * rec,
            improved=1.01 * rec, nrmse_before=nrmse, nrmse_after={"x": 0.02, "p": 0.03},
            located=[loc], verdict="explained", found=["friction at m"], log=["round 1"])
        d.to_json = lambda: {"missing": [], "located": []}
        d.summary = lambda: "friction at m"
        return d
''')
exec(FAKE)          # defines fake_diagnosis() here as in the headless child


def test_the_report_leaves_backend_and_pyplot_figures_alone(tmp_path):
    import matplotlib
    import matplotlib.pyplot as plt

    from hydromech.diagnose.report import plot_diagnosis, write_report

    backend, figures = matplotlib.get_backend(), plt.get_fignums()
    fig = plot_diagnosis(fake_diagnosis(), tmp_path / "plot.png")        # noqa: F821
    paths = write_report(fake_diagnosis(), tmp_path / "report")          # noqa: F821
    assert (tmp_path / "plot.png").stat().st_size > 10_000
    assert os.path.getsize(paths["html"]) > 10_000                       # the plot embedded
    assert matplotlib.get_backend() == backend
    assert plt.get_fignums() == figures          # nothing registered with pyplot, none to close
    assert fig not in [plt.figure(n) for n in plt.get_fignums()]
    assert len(fig.axes) == 6                    # 2 channels x (time, residual, spectrum)


def test_headless_the_report_imports_no_pyplot_and_sets_no_backend(tmp_path):
    script = FAKE + textwrap.dedent(f'''
        import sys
        import matplotlib
        from hydromech.diagnose.report import write_report
        write_report(fake_diagnosis(), {str(tmp_path)!r})
        assert "matplotlib.pyplot" not in sys.modules, "pyplot imported"
        # the backend still to be chosen by matplotlib itself (not set to Agg by hydromech)
        assert matplotlib.rcParams._get("backend") is matplotlib.rcsetup._auto_backend_sentinel
        print("alone")
    ''')
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY",
                                                             "MPLBACKEND")}
    proc = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                          env=env, timeout=300)
    assert proc.returncode == 0 and "alone" in proc.stdout, proc.stderr[-2000:]
