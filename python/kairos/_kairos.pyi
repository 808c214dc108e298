"""Type stubs of the extension module behind ``kairos`` (crates/kairos-py). Use the
package ``kairos``; this layer hands it JSON text and raw ``f64`` buffers."""

from typing import List, Optional, Sequence, Tuple

MULTI_PROCESS: bool
RAPIER: bool

class KairosError(Exception): ...

class ScenarioError(KairosError):
    path: str
    line: int
    column: int
    field: str
    reason: str

class ScheduleError(KairosError):
    field: str
    reason: str

class RunError(KairosError):
    code: int
    run: object

class ArrivalError(RunError): ...

class LogError(KairosError):
    path: str

class SweepError(KairosError):
    path: str

def version() -> str: ...
def serve_arm() -> None: ...
def read_log(
    path: str,
) -> Tuple[List[Tuple[str, List[int], str]], List[Tuple[str, List[Tuple[str, str]]]]]: ...
def sweep(path: str, out: Optional[str], threads: Optional[int], resume: bool) -> str: ...

class Scenario:
    @staticmethod
    def load(path: str) -> "Scenario": ...
    @staticmethod
    def from_toml(text: str, name: str = "<string>") -> "Scenario": ...
    @property
    def name(self) -> str: ...
    @property
    def path(self) -> str: ...
    @property
    def arms(self) -> List[str]: ...
    @property
    def text(self) -> str: ...
    @property
    def dt(self) -> float: ...
    def schedule_json(self) -> str: ...
    def run(
        self,
        plant: Optional[str] = None,
        coupling: Optional[str] = None,
        in_process: bool = True,
        log: Optional[str] = None,
        force: bool = False,
        arm_command: Sequence[str] = ...,
    ) -> "Run": ...

class Run:
    @property
    def summary_json(self) -> str: ...
    @property
    def code(self) -> int: ...
    @property
    def verdict(self) -> str: ...
    @property
    def log_path(self) -> Optional[str]: ...
    @property
    def arms(self) -> List[str]: ...
    def trajectory_raw(self, name: str) -> Tuple[List[str], bytes]: ...
