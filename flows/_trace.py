"""A flow's running record: which version of each artifact it has, and how each stage ended."""

from __future__ import annotations

import time

from knoxel.errors import KnoxelError, StageError
from knoxel.progress import status
from knoxel.store import ArtifactRef
from knoxel.tasks import STAGES, TASKS, RunSpec, StageResult


class Trace:
    """Runs stages in the order a flow calls them, feeding each the refs the others made."""

    def __init__(self, spec: RunSpec, pinned: dict[str, ArtifactRef] | None = None, until: str | None = None,
                 start: str | None = None):
        self.spec = spec
        self.until = until
        self.start = start  # stages before it are not run: their outputs are the pinned (stored) ones
        self._stopped = False
        self._started = start is None
        self.refs: dict[str, ArtifactRef] = dict(pinned or {})
        self.results: list[StageResult] = []

    def step(self, name: str) -> dict[str, ArtifactRef] | None:
        """Run stage ``name`` as a Prefect task; None when it is skipped (after ``until``, or no input)."""
        if self._stopped:
            self.results.append(StageResult(stage=name, state="Skipped", message=f"after --until {self.until}"))
            return None
        if name == self.until:
            self._stopped = True
        self._started = self._started or name == self.start
        if not self._started:
            return self._stored(name)
        stage = STAGES[name]  # every stage of ORDER is imported by tasks/__init__.py, or nothing runs
        missing = [i for i in stage.inputs if i not in self.refs]
        if missing:
            self.results.append(StageResult(stage=name, state="Skipped", message=f"no input {', '.join(missing)}"))
            return None
        inputs = {i: self.refs[i] for i in stage.inputs}
        started = time.time()
        with status(name):  # on a terminal, a live line while it runs (the long ones add their bars)
            state = TASKS[name](self.spec, inputs, return_state=True)
        seconds = time.time() - started
        if state.is_failed() or state.is_crashed():
            exc = state.result(raise_on_failure=False)
            self.results.append(StageResult(stage=name, state="Failed", seconds=seconds, message=str(exc)))
            if isinstance(exc, KnoxelError):
                if not isinstance(exc, StageError) and exc.exit_code == 1:
                    raise StageError(name, str(exc)) from exc
                raise exc
            raise StageError(name, f"{type(exc).__name__}: {exc}") from (exc if isinstance(exc, BaseException) else None)
        outputs = state.result()
        self.refs.update(outputs)
        self.results.append(StageResult(stage=name, state=state.name, outputs=outputs, seconds=seconds))
        return outputs

    def _stored(self, name: str) -> dict[str, ArtifactRef]:
        """A stage before ``start``: its outputs as the store has them (``pinned``), not run."""
        outputs = {o: self.refs[o] for o in STAGES[name].outputs if o in self.refs}
        self.results.append(StageResult(stage=name, state="Stored", outputs=outputs,
                                        message=f"not run: before --from {self.start}"))
        return outputs

    def record(self) -> dict:
        return {
            "scenario": self.spec.scenario_path,
            "overrides": self.spec.overrides,
            "artifacts": {k: v.version for k, v in self.refs.items()},
            "stages": [r.model_dump(mode="json") for r in self.results],
        }
