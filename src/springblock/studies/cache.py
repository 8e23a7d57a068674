"""Finished realisations on disk, one small ensemble file per run, so that batches resume run by run.

An interrupted batch loses only the runs in flight, and an ensemble grown from R to R' > R
realisations reruns only the new ones (realisation k of a base seed is the same run whatever R).
A cache may also be given a run archive (:class:`~springblock.studies.archive.RunArchive`, the
compact committed form of another cache): a run found there is taken as done.
"""

from __future__ import annotations

from pathlib import Path

from springblock.studies.archive import RunArchive
from springblock.studies.ensemble import EnsembleResult
from springblock.studies.ensemble_io import load_ensemble, save_ensemble
from springblock.studies.realisation import Realisation
from springblock.studies.tasks import RunSpec


class RealisationCache:
    """Finished realisations under ``folder``, one NetCDF file per run (``<run key>.nc``: an
    ensemble of one realisation, with its coefficients, statuses and series).

    A run that failed for a reason outside the model (an exception, a lost worker) is not kept;
    a file that cannot be read, or that holds another run, is ignored and the run is redone.
    ``hits`` counts the realisations found by :meth:`get` and ``stored`` those kept by
    :meth:`put`, since this object was made (what a batch reused and what it computed);
    ``restored`` those of ``hits`` that came from ``archive`` (runs without their series, taken
    where the folder has no file of their own). A run looked up twice counts once.
    """

    def __init__(self, folder: str | Path, archive: RunArchive | None = None):
        self.folder = Path(folder)
        self.archive = archive
        self.stored = 0
        # run keys, not calls: a caller may look a run up again (a context first tries to make a
        # whole ensemble from finished runs, then hands the batch the ensembles it could not)
        self._hits: set[str] = set()
        self._restored: set[str] = set()

    @property
    def hits(self) -> int:
        """How many distinct runs :meth:`get` found."""
        return len(self._hits)

    @property
    def restored(self) -> int:
        """How many of :attr:`hits` came from the archive."""
        return len(self._restored)

    def path(self, spec: RunSpec) -> Path:
        """The file of the run ``spec``."""
        return self.folder / f"{spec.key()}.nc"

    def get(self, spec: RunSpec) -> Realisation | None:
        """The realisation of ``spec`` if its file holds it, else None."""
        path = self.path(spec)
        e = None
        if path.exists():
            try:
                e = load_ensemble(path)
            except Exception:  # unreadable (truncated, not NetCDF): recomputed
                e = None
        key = spec.key()
        if e is not None and e.R == 1 and e.spec.key() == key:
            self._hits.add(key)
            return e.realisations[0]
        if self.archive is not None:
            r = self.archive.get(key, int(spec.params.seed))
            if r is not None:
                self._hits.add(key)
                self._restored.add(key)
                return r
        return None

    def put(self, spec: RunSpec, realisation: Realisation) -> None:
        """Keep the realisation of ``spec`` (not if its run failed)."""
        if realisation.is_failure:
            return
        seed = int(spec.params.seed)
        e = EnsembleResult(spec=spec, base_seed=seed, seeds=[seed], realisations=[realisation])
        save_ensemble(e, self.path(spec))
        self.stored += 1
