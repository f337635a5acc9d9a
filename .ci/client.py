"""A client generated from openapi.yaml, used as a front end would: submit a
job, poll it, fetch its results; and submit an invalid spec. Run by
.ci/client.sh with the generated package `tbis_client` on PYTHONPATH.

usage: python3 client.py http://HOST:PORT
"""

import sys
import time

from tbis_client import Client
from tbis_client.api.jobs import get_job, submit_job
from tbis_client.api.results import get_results, get_series
from tbis_client.models import Job, JobSpec, JobStatus, Problem, ResultsIndex, Series
from tbis_client.models.get_series_format import GetSeriesFormat

# A coarse beam run of a few seconds at most: 16 elements, two cars,
# 0.5 m steps, no irregularity. The step is coarse for the deck's
# accelerations, so the job carries a warning at /analysis/dt.
SPEC = {
    "name": "ci client",
    "bridge": {"model": "beam", "beam": {"elements_per_span": 16}},
    "irregularity": {"kind": "none"},
    "train": {"cars": 2},
    "analysis": {"dx": 0.5, "lead_in": 10, "lead_out": 10},
}
PATIENCE_S = 60.0


def check(condition, what):
    if not condition:
        sys.exit(f"client: FAILED: {what}")


def main(base_url):
    client = Client(base_url=base_url, raise_on_unexpected_status=True)

    response = submit_job.sync_detailed(client=client, body=JobSpec.from_dict(SPEC))
    check(response.status_code == 202, f"submit: {response.status_code} {response.content!r}")
    job = response.parsed
    check(isinstance(job, Job), f"submit parsed as {type(job).__name__}")
    check(response.headers["location"] == f"/v1/jobs/{job.id}", "Location of the job")
    # The spec as run, every default filled in: dx became dt = 0.5 m / (300 km/h).
    check(abs(job.spec.analysis.dt - 0.5 / (300 / 3.6)) < 1e-12, f"dt {job.spec.analysis.dt}")
    print(f"client: submitted {job.id} ({job.status.value}), dt = {job.spec.analysis.dt:.4g} s")

    deadline = time.monotonic() + PATIENCE_S
    while job.status in (JobStatus.QUEUED, JobStatus.RUNNING):
        check(time.monotonic() < deadline, f"job {job.id} still {job.status.value}")
        time.sleep(0.1)
        job = get_job.sync(job.id, client=client)
        check(isinstance(job, Job), "get_job parsed as a Job")
    check(job.status == JobStatus.SUCCEEDED, f"job ended {job.status.value}: {job.error}")
    print(f"client: {job.status.value} after {job.attempts} attempt(s)")

    index = get_results.sync(job.id, client=client)
    check(isinstance(index, ResultsIndex), "results parsed as a ResultsIndex")
    check(
        [w.to_dict() for w in index.warnings] == [w.to_dict() for w in job.warnings],
        "the results and the job give the same warnings",
    )
    check([w.pointer for w in job.warnings] == ["/analysis/dt"], f"warnings {job.warnings}")
    print(f"client: {index.steps} steps, f1 = {index.frequencies_hz[0]:.4g} Hz, "
          f"series {', '.join(index.series)}")
    print(f"client: warning {job.warnings[0].pointer}: {job.warnings[0].detail}")

    series = get_series.sync(
        job.id, "bridge_displacement", client=client, format_=GetSeriesFormat.JSON, every=10
    )
    check(isinstance(series, Series), "series parsed as a Series")
    check(len(series.t) == len(range(0, index.steps + 1, 10)), f"{len(series.t)} samples")
    low = min(min(c.values) for c in series.columns)
    print(f"client: {series.name} [{series.unit}]: {len(series.t)} samples, min {low:.4g}")
    check(low < 0, "the deck deflects")

    response = submit_job.sync_detailed(
        client=client, body=JobSpec.from_dict({"bridge": {"model": "beam", "spans": 0}})
    )
    problem = response.parsed
    check(response.status_code == 422 and isinstance(problem, Problem), "invalid spec is a 422")
    check([e.pointer for e in problem.errors] == ["/bridge/spans"], f"{problem.errors}")
    print(f"client: invalid spec refused: {problem.errors[0].pointer} {problem.errors[0].detail}")
    print("client: ok")


if __name__ == "__main__":
    main(sys.argv[1])
