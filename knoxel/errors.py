"""The errors a user can cause. The CLI prints each as one line and exits with its code."""


class KnoxelError(Exception):
    """A fault the user can act on; ``exit_code`` is what the CLI returns."""

    exit_code = 1

    def line(self) -> str:
        return str(self)


class ScenarioError(KnoxelError):
    """A scenario file that breaks the contract: file, key path and fault."""

    exit_code = 2

    def __init__(self, file: str, path: str, message: str):
        super().__init__(f"{file}: {path}: {message}")
        self.file, self.path, self.message = file, path, message


class InputError(KnoxelError):
    """Bad command-line input or a missing/pinned artifact version that does not exist."""

    exit_code = 2


class ArtifactError(KnoxelError):
    """A stored artifact that cannot be trusted: checksum mismatch, schema violation."""

    exit_code = 3


class StoreBusyError(KnoxelError):
    """gc refused: a pipeline is running in the data dir and may need what gc would remove."""

    exit_code = 1


class StageError(KnoxelError):
    """A stage that ran and failed (a planner that found no plan, say)."""

    exit_code = 1

    def __init__(self, stage: str, message: str):
        super().__init__(f"stage {stage}: {message}")
        self.stage, self.message = stage, message


class GoalNotReached(KnoxelError):
    """A run whose learned goal does not hold at the end, after all replans: as the learning robot
    perceives it, or by the simulator's truth (a perception error)."""

    exit_code = 1


class BlindfoldError(PermissionError):
    """A stage that learns reached for what it may not know: the scenario (its ``expect``
    block, the demonstration steps) or the simulator's true poses. Always a bug in the
    stage, never the user's fault, so it is not a ``KnoxelError``."""
