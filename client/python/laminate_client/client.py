"""A small typed client of laminate-server for optimisation pipelines.

Every call goes over gRPC (JobService, StudyService) with the modules
generated from the protos at build time (build/python). Failures come in
three kinds an optimiser can act on:

* NumericalFailure: the run itself failed (the solver stopped it as
  UNSTABLE, or the job failed for a numerical reason). Retrying the same
  point gives the same failure: record it as a failed trial.
* RetryableError: the infrastructure failed (server UNAVAILABLE, a deadline
  exceeded, a worker lost and the job's attempts used up). The client has
  already retried `retries` times with exponential back-off; the point itself
  is fine and may be tried again later.
* InvalidRequest: the server refused the request (a scene outside the limits,
  an unknown id). A bug in the search space or the caller, not in the point.
"""

from __future__ import annotations

import time
import uuid
from dataclasses import dataclass, field
from typing import Any, Callable, Dict, List, Mapping, Optional, Sequence, Union

import grpc
from google.protobuf import json_format

from laminate.v1 import jobs_pb2, jobs_pb2_grpc, result_pb2, scene_pb2

try:  # StudyService (ballistic limits as server-side studies)
    from laminate.v1 import study_pb2, study_pb2_grpc
except ImportError:  # pragma: no cover - a server without studies
    study_pb2 = study_pb2_grpc = None

# gRPC codes that say "the service, not the request": retried.
RETRYABLE_CODES = frozenset(
    {
        grpc.StatusCode.UNAVAILABLE,
        grpc.StatusCode.DEADLINE_EXCEEDED,
        grpc.StatusCode.RESOURCE_EXHAUSTED,
        grpc.StatusCode.ABORTED,
    }
)

SceneLike = Union[scene_pb2.Scene, Mapping[str, Any], str]


class LaminateError(Exception):
    """Base of every error of this client."""


class InvalidRequest(LaminateError):
    """The server refused the request; `code` is the gRPC status code."""

    def __init__(self, message: str, code: grpc.StatusCode):
        super().__init__(message)
        self.code = code


class RetryableError(LaminateError):
    """An infrastructure failure, still there after the client's retries."""

    def __init__(self, message: str, code: Optional[grpc.StatusCode] = None, attempts: int = 0):
        super().__init__(message)
        self.code = code
        self.attempts = attempts


class NumericalFailure(LaminateError):
    """The run failed numerically (UNSTABLE): a failed point, not retryable."""

    def __init__(self, message: str, job_id: str, outcome: str, reason: str,
                 summary: Optional[result_pb2.RunSummary] = None):
        super().__init__(message)
        self.job_id = job_id
        self.outcome = outcome
        self.reason = reason
        self.summary = summary


@dataclass(frozen=True)
class RunResult:
    """A finished run: the numbers an optimiser reads, and the full summary."""

    job_id: str
    outcome: str  # PERFORATED, DEFEATED, TIME_LIMIT
    impact_velocity_m_s: float
    residual_velocity_m_s: float
    energy_absorbed_j: float
    perforated: bool
    energy_residual: float
    wall_time_s: float
    cached: bool
    summary: result_pb2.RunSummary = field(repr=False, compare=False)


@dataclass(frozen=True)
class BallisticLimit:
    """The lowest perforating velocity, bracketed to `high - low`."""

    low_m_s: float   # highest velocity that did not perforate
    high_m_s: float  # lowest velocity that perforated
    limit_m_s: float
    runs: int
    converged: bool
    method: str  # "study" (server StudyService) or "client bisection"
    study_id: str = ""
    members: List[RunResult] = field(default_factory=list, repr=False)


def _scene_message(scene: SceneLike) -> scene_pb2.Scene:
    if isinstance(scene, scene_pb2.Scene):
        return scene
    if isinstance(scene, str):  # a path to a scene JSON file
        with open(scene, encoding="utf-8") as f:
            return json_format.Parse(f.read(), scene_pb2.Scene())
    return json_format.ParseDict(dict(scene), scene_pb2.Scene())


class Client:
    """laminate-server over gRPC: submit, wait, result, series, ballistic_limit."""

    def __init__(self, target: str = "127.0.0.1:50051", *, retries: int = 4,
                 backoff_s: float = 0.2, rpc_timeout_s: float = 60.0,
                 job_attempts: int = 2, channel: Optional[grpc.Channel] = None):
        self._channel = channel or grpc.insecure_channel(target)
        self._jobs = jobs_pb2_grpc.JobServiceStub(self._channel)
        self._studies = study_pb2_grpc.StudyServiceStub(self._channel) if study_pb2_grpc else None
        self.retries = retries
        self.backoff_s = backoff_s
        self.rpc_timeout_s = rpc_timeout_s
        # Submissions of one point when its job is lost to infrastructure.
        self.job_attempts = job_attempts

    def close(self) -> None:
        self._channel.close()

    def __enter__(self) -> "Client":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # --- transport -----------------------------------------------------------

    def _call(self, method: Callable, request, *, timeout_s: Optional[float] = None):
        """One unary RPC, retried on infrastructure codes (every call here is
        idempotent: submissions carry a request id)."""
        last: Optional[grpc.RpcError] = None
        for attempt in range(self.retries + 1):
            try:
                return method(request, timeout=timeout_s or self.rpc_timeout_s)
            except grpc.RpcError as e:  # grpc.Call
                code = e.code()
                if code not in RETRYABLE_CODES:
                    raise InvalidRequest(f"{code.name}: {e.details()}", code) from None
                last = e
                if attempt < self.retries:
                    time.sleep(self.backoff_s * (2 ** attempt))
        raise RetryableError(
            f"{last.code().name} after {self.retries + 1} attempts: {last.details()}",
            last.code(), self.retries + 1)

    # --- jobs ----------------------------------------------------------------

    def submit(self, scene: SceneLike, *, velocity_m_s: Optional[float] = None,
               labels: Optional[Mapping[str, str]] = None, force: bool = False,
               request_id: Optional[str] = None) -> str:
        """Queues a run; returns its job id. `scene` is a Scene message, a
        dict in the Protobuf JSON mapping, or a path to a scene JSON file."""
        request = jobs_pb2.SubmitJobRequest(
            scene=_scene_message(scene), force=force,
            request_id=request_id or uuid.uuid4().hex)
        if velocity_m_s is not None:
            request.velocity_m_s = velocity_m_s
        for k, v in (labels or {}).items():
            request.labels[k] = v
        return self._call(self._jobs.SubmitJob, request).id

    def get(self, job_id: str) -> jobs_pb2.Job:
        return self._call(self._jobs.GetJob, jobs_pb2.GetJobRequest(id=job_id, omit_scene=True))

    def wait(self, job_id: str, timeout_s: Optional[float] = None) -> jobs_pb2.Job:
        """Polls until the job is final (back-off 20 ms to 0.5 s)."""
        final = (jobs_pb2.Job.SUCCEEDED, jobs_pb2.Job.FAILED, jobs_pb2.Job.CANCELLED)
        deadline = None if timeout_s is None else time.monotonic() + timeout_s
        delay = 0.02
        while True:
            job = self.get(job_id)
            if job.state in final:
                return job
            if deadline is not None and time.monotonic() > deadline:
                raise RetryableError(f"job {job_id} still {jobs_pb2.Job.State.Name(job.state)} "
                                     f"after {timeout_s} s", grpc.StatusCode.DEADLINE_EXCEEDED)
            time.sleep(delay)
            delay = min(0.5, delay * 1.5)

    def result(self, job_id: str) -> RunResult:
        """The result of a final job; raises NumericalFailure (UNSTABLE or a
        numerical failure), RetryableError (the job was lost to the
        infrastructure) or LaminateError (cancelled, not final)."""
        job = self.get(job_id)
        outcome = result_pb2.Outcome.Name(job.summary.outcome) if job.HasField("summary") else ""
        if job.state == jobs_pb2.Job.FAILED:
            if job.failure_kind == jobs_pb2.NUMERICAL or outcome == "UNSTABLE":
                reason = job.summary.stop_reason if job.HasField("summary") else job.error
                raise NumericalFailure(f"job {job_id} failed numerically: {reason or job.error}",
                                       job_id, outcome or "FAILED", reason or job.error,
                                       job.summary if job.HasField("summary") else None)
            raise RetryableError(f"job {job_id} failed ({jobs_pb2.FailureKind.Name(job.failure_kind)}): "
                                 f"{job.error}", attempts=job.attempts)
        if job.state == jobs_pb2.Job.CANCELLED:
            raise LaminateError(f"job {job_id} was cancelled")
        if job.state != jobs_pb2.Job.SUCCEEDED:
            raise LaminateError(f"job {job_id} is {jobs_pb2.Job.State.Name(job.state)}: not final")
        r = self._call(self._jobs.GetResult, jobs_pb2.GetResultRequest(id=job_id))
        s = r.summary
        if s.outcome == result_pb2.UNSTABLE:  # never SUCCEEDED, but be sure
            raise NumericalFailure(f"job {job_id} is UNSTABLE: {s.stop_reason}", job_id,
                                   "UNSTABLE", s.stop_reason, s)
        return RunResult(
            job_id=job_id, outcome=result_pb2.Outcome.Name(s.outcome),
            impact_velocity_m_s=s.impact_velocity_m_s,
            residual_velocity_m_s=s.residual_velocity_m_s,
            energy_absorbed_j=s.energy_absorbed_j,
            perforated=s.outcome == result_pb2.PERFORATED,
            energy_residual=s.energy_residual, wall_time_s=s.wall_time_s,
            cached=r.cached, summary=s)

    def run(self, scene: SceneLike, *, velocity_m_s: Optional[float] = None,
            labels: Optional[Mapping[str, str]] = None, force: bool = False,
            timeout_s: Optional[float] = None) -> RunResult:
        """submit + wait + result. A job lost to the infrastructure is
        submitted again (up to `job_attempts` times) before RetryableError."""
        message = _scene_message(scene)
        for attempt in range(self.job_attempts):
            job_id = self.submit(message, velocity_m_s=velocity_m_s, labels=labels,
                                 force=force or attempt > 0)
            self.wait(job_id, timeout_s)
            try:
                return self.result(job_id)
            except RetryableError:
                if attempt + 1 == self.job_attempts:
                    raise
        raise AssertionError("unreachable")

    def series(self, job_id: str, columns: Sequence[str] = ()) -> Dict[str, List[float]]:
        """The time series as {column: values}; retried as a whole."""
        request = jobs_pb2.GetTimeSeriesRequest(id=job_id, columns=list(columns))
        last = None
        for attempt in range(self.retries + 1):
            try:
                names: List[str] = []
                values: List[float] = []
                for chunk in self._jobs.GetTimeSeries(request, timeout=self.rpc_timeout_s):
                    if chunk.columns:
                        names = list(chunk.columns)
                    values.extend(chunk.values)
                n = len(names)
                return {c: values[i::n] for i, c in enumerate(names)} if n else {}
            except grpc.RpcError as e:
                if e.code() not in RETRYABLE_CODES:
                    raise InvalidRequest(f"{e.code().name}: {e.details()}", e.code()) from None
                last = e
                time.sleep(self.backoff_s * (2 ** attempt))
        raise RetryableError(f"{last.code().name}: {last.details()}", last.code(), self.retries + 1)

    # --- ballistic limit -----------------------------------------------------

    def ballistic_limit(self, scene: SceneLike, low_m_s: float, high_m_s: float, *,
                        tolerance_m_s: float = 1.0, max_runs: int = 40,
                        use_study: bool = True, timeout_s: Optional[float] = None) -> BallisticLimit:
        """The lowest perforating velocity to `tolerance_m_s`. By default as a
        server-side BallisticLimit study (StudyService: the members run in
        parallel on the workers, are stored and cached); with
        use_study=False, or against a server without StudyService
        (UNIMPLEMENTED), by bisection here on top of run()."""
        message = _scene_message(scene)
        if use_study and self._studies is not None:
            try:
                return self._study_limit(message, low_m_s, high_m_s, tolerance_m_s, max_runs, timeout_s)
            except InvalidRequest as e:
                if e.code != grpc.StatusCode.UNIMPLEMENTED:
                    raise
        return self._bisect_limit(message, low_m_s, high_m_s, tolerance_m_s, max_runs, timeout_s)

    def _study_limit(self, scene, low, high, tol, max_runs, timeout_s) -> BallisticLimit:
        study = study_pb2.Study(name="ballistic limit (python client)", scene=scene)
        study.ballistic_limit.low_m_s = low
        study.ballistic_limit.high_m_s = high
        study.ballistic_limit.tolerance_m_s = tol
        study.ballistic_limit.max_runs = max_runs
        job = self._call(self._studies.SubmitStudy,
                         study_pb2.SubmitStudyRequest(study=study, request_id=uuid.uuid4().hex))
        deadline = None if timeout_s is None else time.monotonic() + timeout_s
        delay = 0.05
        final = (study_pb2.StudyJob.SUCCEEDED, study_pb2.StudyJob.FAILED, study_pb2.StudyJob.CANCELLED)
        while job.state not in final:
            if deadline is not None and time.monotonic() > deadline:
                raise RetryableError(f"study {job.id} not final after {timeout_s} s",
                                     grpc.StatusCode.DEADLINE_EXCEEDED)
            time.sleep(delay)
            delay = min(0.5, delay * 1.5)
            job = self._call(self._studies.GetStudy, study_pb2.GetStudyRequest(id=job.id, omit_scene=True))
        r = job.result
        if job.state != study_pb2.StudyJob.SUCCEEDED:
            unstable = [m for m in r.members if m.outcome == result_pb2.UNSTABLE]
            if unstable:
                m = unstable[0]
                raise NumericalFailure(f"study {job.id}: member at {m.impact_velocity_m_s} m/s is "
                                       f"UNSTABLE: {m.stop_reason}", m.job_id, "UNSTABLE", m.stop_reason)
            raise RetryableError(f"study {job.id} {study_pb2.StudyJob.State.Name(job.state)}: {job.error}")
        bl = r.ballistic_limit
        return BallisticLimit(low_m_s=bl.low_m_s, high_m_s=bl.high_m_s, limit_m_s=bl.limit_m_s,
                              runs=bl.runs_used, converged=bl.converged, method="study", study_id=job.id)

    def _bisect_limit(self, scene, low, high, tol, max_runs, timeout_s) -> BallisticLimit:
        members: List[RunResult] = []

        def probe(v: float) -> bool:
            r = self.run(scene, velocity_m_s=v, timeout_s=timeout_s)
            members.append(r)
            return r.perforated

        # Bracket: low must stop, high must perforate (widened as the study does).
        while probe(low):
            if len(members) >= max_runs:
                return BallisticLimit(0.0, low, low, len(members), False, "client bisection", members=members)
            high, low = low, low / 2
        while not probe(high):
            if len(members) >= max_runs:
                return BallisticLimit(high, float("inf"), float("inf"), len(members), False,
                                      "client bisection", members=members)
            low, high = high, high * 2
        while high - low > tol and len(members) < max_runs:
            mid = 0.5 * (low + high)
            if probe(mid):
                high = mid
            else:
                low = mid
        return BallisticLimit(low, high, 0.5 * (low + high), len(members), high - low <= tol,
                              "client bisection", members=members)
