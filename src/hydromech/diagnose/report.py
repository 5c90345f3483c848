"""The diagnosis report: report.json (stable keys other tools read), report.html with the
plots embedded, and the figure itself."""
from __future__ import annotations

import base64
import html
import io
import json
import os

import numpy as np


def plot_diagnosis(diag, path=None):
    """Recording vs nominal vs improved, residuals in time and their spectra, per channel.
    Saves to ``path`` when given; returns the matplotlib Figure."""
    # a Figure of its own, not pyplot's: the user's backend and open figures stay as they are
    from matplotlib.figure import Figure
    from scipy import signal
    n = len(diag.channels)
    fig = Figure(figsize=(15, 3.0 * n))
    axes = fig.subplots(n, 3, squeeze=False)
    t = diag.times
    fs = 1.0 / (t[1] - t[0])
    for j, ch in enumerate(diag.channels):
        rec, nom, imp = diag.recorded[:, j], diag.nominal[:, j], diag.improved[:, j]
        ax = axes[j, 0]
        ax.plot(t, rec, "k", lw=0.8, label="recording")
        ax.plot(t, nom, "C1", lw=0.8, label=f"nominal (NRMSE {diag.nrmse_before[ch]:.3g})")
        ax.plot(t, imp, "C2", lw=0.8, label=f"improved (NRMSE {diag.nrmse_after[ch]:.3g})")
        ax.set_ylabel(ch)
        ax.legend(fontsize=7, loc="upper right")
        ax = axes[j, 1]
        ax.plot(t, nom - rec, "C1", lw=0.6, label="nominal - recording")
        ax.plot(t, imp - rec, "C2", lw=0.6, label="improved - recording")
        for loc in diag.located:
            if loc.channel == ch:
                for a, b in loc.where:
                    ax.axvspan(a, b, color="C3", alpha=0.1)
        ax.legend(fontsize=7)
        ax = axes[j, 2]
        nper = int(min(len(t) // 4, 2 ** int(np.log2(max(fs, 64)))))
        for y, c, lab in ((rec, "k", "recording"), (nom - rec, "C1", "nominal residual"),
                          (imp - rec, "C2", "improved residual")):
            f, p = signal.welch(y, fs=fs, nperseg=max(nper, 32))
            ax.semilogy(f[1:], p[1:], c, lw=0.8, label=lab)
        ax.set_xlabel("frequency [Hz]")
        ax.legend(fontsize=7)
    axes[-1, 0].set_xlabel("time [s]")
    axes[-1, 1].set_xlabel("time [s]")
    fig.suptitle(f"hydromech diagnosis ({diag.verdict}): "
                 + (", ".join(diag.found) or "nothing added"))
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=100)
    return fig


def write_report(diag, directory) -> dict:
    """Write report.json and report.html (plots embedded) into ``directory``; returns the
    paths written."""
    os.makedirs(directory, exist_ok=True)
    data = diag.to_json()
    jpath = os.path.join(directory, "report.json")
    _atomic_write(jpath, json.dumps(data, indent=2, default=_json_default))
    fig = plot_diagnosis(diag)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=90)
    img = base64.b64encode(buf.getvalue()).decode()
    rows = "".join(f"<tr><td>{html.escape(c)}</td><td>{diag.nrmse_before[c]:.4g}</td>"
                   f"<td>{diag.nrmse_after[c]:.4g}</td></tr>" for c in diag.channels)
    missing = "".join(
        f"<li><b>{html.escape(m['effect'])}</b> at {html.escape(m['component'])}: "
        f"{html.escape(m.get('description', ''))} "
        + ", ".join(f"{html.escape(k)} = {v:.4g}" + (f" &plusmn; {m['uncertainty'][k]:.2g}"
                                                     if m['uncertainty'].get(k) else "")
                    for k, v in m["parameters"].items() if isinstance(v, (int, float)))
        + "</li>" for m in data["missing"])
    located = "".join(f"<li>{html.escape(l['channel'])}: {html.escape(l['condition'] or '')} "
                      f"segments {l['where'][:4]} band {l['band']}</li>" for l in data["located"])
    log = "<br>".join(html.escape(x) for x in diag.log)
    page = f"""<!doctype html><html><head><meta charset="utf-8"><title>hydromech diagnosis</title>
<style>body{{font-family:sans-serif;max-width:1500px;margin:auto}} td,th{{padding:2px 10px}}</style>
</head><body><h1>hydromech diagnosis</h1>
<h2>Answer</h2><pre>{html.escape(diag.summary())}</pre>
<h2>Missing physics</h2><ol>{missing}</ol>
<h2>Fit per channel (NRMSE)</h2><table><tr><th>channel</th><th>before</th><th>after</th></tr>{rows}</table>
<h2>Where the mismatch is</h2><ul>{located}</ul>
<h2>Plots</h2><img src="data:image/png;base64,{img}" style="width:100%">
<h2>Search log</h2><p style="font-size:small">{log}</p>
</body></html>"""
    hpath = os.path.join(directory, "report.html")
    _atomic_write(hpath, page)
    return {"json": jpath, "html": hpath}


def _json_default(o):
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    raise TypeError(type(o).__name__)


def _atomic_write(path, text):
    tmp = f"{path}.tmp{os.getpid()}"
    with open(tmp, "w") as fh:
        fh.write(text)
    os.replace(tmp, path)
