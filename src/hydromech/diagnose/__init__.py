"""Virtual test against a recording: locate the mismatch, name the missing physics, add it,
refit, show the improvement (``hydromech.diagnose``)."""
from .candidates import EFFECTS, Candidate, FitParam, candidates_for
from .engine import Diagnosis, Effect, diagnose, play_back
from .localise import Located, locate, nrmse
from .recording import Recording, RecordingError, load_recording
from .report import plot_diagnosis, write_report

__all__ = ["diagnose", "play_back", "Diagnosis", "Effect", "EFFECTS", "Candidate", "FitParam",
           "candidates_for", "Located", "locate", "nrmse", "Recording", "RecordingError",
           "load_recording", "plot_diagnosis", "write_report"]


class _CallableModule(__import__("types").ModuleType):
    """``hydromech.diagnose(...)`` calls :func:`diagnose`, while ``hydromech.diagnose.X``
    still reaches the package's modules."""

    def __call__(self, *args, **kwargs):
        return diagnose(*args, **kwargs)


__import__("sys").modules[__name__].__class__ = _CallableModule
