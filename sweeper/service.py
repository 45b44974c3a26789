"""Service mode: the sweep's driver runs on the cluster as a Ray Job, so the sweep goes on when
the user's laptop disconnects. The job id is stored in the study for `status` and `cancel`."""

from __future__ import annotations

import time
from typing import Any

from sweeper.driver import prepare
from sweeper.errors import SweeperError
from sweeper.spec import SweepSpec
from sweeper.study.store import Study

JOB_ATTR = "ray_job"
FINAL_STATES = ("STOPPED", "SUCCEEDED", "FAILED")


def _client(cluster: str) -> Any:
    from ray.job_submission import JobSubmissionClient

    try:
        return JobSubmissionClient(cluster)
    except (ConnectionError, RuntimeError, ValueError) as exc:
        raise SweeperError(
            f"Ray cluster {cluster}: cannot reach its job service ({exc}); give the head's "
            "dashboard address, e.g. http://HEAD:8265"
        ) from None


def submit_job(spec: SweepSpec, storage_url: str, cluster: str, extend: bool = False) -> str:
    """Create (or extend) the study here, then run its driver on the cluster; returns the job
    id. The storage URL reaches the job as an environment variable, never on its command line;
    the cluster must reach that storage (PostgreSQL for a real cluster)."""
    study = prepare(spec, storage_url, extend, local_workers=False)  # the nodes write there
    running = job_state(study)
    if running in ("PENDING", "RUNNING"):
        job = study.user_attrs[JOB_ATTR]["job_id"]
        raise SweeperError(f"study {spec.study!r} has job {job} {running}; cancel it first")
    client = _client(cluster)
    job_id = client.submit_job(
        entrypoint=f"python -m sweeper.cli resume {spec.study} --address auto",
        # the driver gets 30 s after SIGTERM to re-enqueue its running trials (Ray's default: 3)
        runtime_env={
            "env_vars": {"SWEEPER_STORAGE": storage_url, "RAY_JOB_STOP_WAIT_TIME_S": "30"}
        },
        metadata={"study": spec.study},
    )
    study.set_user_attr(JOB_ATTR, {"cluster": cluster, "job_id": job_id, "submitted": time.time()})
    return job_id


def job_state(study: Study) -> str | None:
    """The Ray Job state of a study submitted with --cluster (None for local studies)."""
    job = study.user_attrs.get(JOB_ATTR)
    if not job:
        return None
    try:
        return str(_client(job["cluster"]).get_job_status(job["job_id"]).value)
    except SweeperError:
        return "UNKNOWN (cluster unreachable)"
    except RuntimeError:  # the cluster was restarted and no longer knows the job
        return "UNKNOWN (job not found)"


def cancel(study: Study, timeout_s: float = 60.0) -> str:
    """Stop a study's job: its driver re-enqueues running trials (they keep their checkpoints)
    and exits. Returns the job's final state."""
    job = study.user_attrs.get(JOB_ATTR)
    if not job:
        raise SweeperError(
            f"study {study.study_name!r} was not submitted with --cluster; stop its driver "
            "with Ctrl-C (or SIGTERM)"
        )
    client = _client(job["cluster"])
    try:
        client.stop_job(job["job_id"])
        deadline = time.time() + timeout_s
        state = str(client.get_job_status(job["job_id"]).value)
        while state not in FINAL_STATES and time.time() < deadline:
            time.sleep(1)
            state = str(client.get_job_status(job["job_id"]).value)
    except RuntimeError as exc:  # the cluster no longer knows the job
        raise SweeperError(f"job {job['job_id']} on {job['cluster']}: {exc}") from None
    return state
