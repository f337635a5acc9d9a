openapi: 3.0.3
info:
  title: tbis — train–bridge interaction simulation
  version: 1.0.0
  description: |
    Submit a job spec (a train crossing a beam or plate bridge), watch its
    progress, read its results. All quantities are SI except `speed_kmh`.
    Errors are `application/problem+json` (RFC 9457); a spec that fails
    validation carries an `errors` list of JSON Pointers into the submitted
    document. The model behind the numbers: docs/MODEL.md.
servers:
  - url: http://127.0.0.1:8080
tags:
  - name: jobs
  - name: results
  - name: plots
  - name: trains
  - name: page
  - name: service
paths:
  /v1/jobs:
    post:
      tags: [jobs]
      operationId: submitJob
      summary: Submit a job spec
      description: |
        The spec is validated at once; every default is filled in and the
        normalised spec is what the job runs (see `spec` in the response).
        Unknown fields are an error. The body must be sent as
        `application/json` (any other type, `+json` types included, is a
        415): a web page cannot send that cross-origin without a CORS
        preflight, so no page a user visits can queue jobs.

        A spec with `sweep` is queued as runs that any worker claims (every
        train at every speed, then one static crawl per train for
        `dynamic_factor`): the response's `sweep.runs` says how many, and
        `GET /v1/jobs/{id}/sweep` reports them as they finish.
      requestBody:
        required: true
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/JobSpec'
            example:
              bridge: { model: beam }
      responses:
        '202':
          description: Accepted and queued.
          headers:
            Location:
              description: URL of the job resource.
              schema: { type: string }
          content:
            application/json:
              schema: { $ref: '#/components/schemas/Job' }
        '400': { $ref: '#/components/responses/BadRequest' }
        '413': { $ref: '#/components/responses/PayloadTooLarge' }
        '415': { $ref: '#/components/responses/UnsupportedMediaType' }
        '422': { $ref: '#/components/responses/Unprocessable' }
        '500': { $ref: '#/components/responses/Internal' }
    get:
      tags: [jobs]
      operationId: listJobs
      summary: List jobs, newest first
      parameters:
        - name: status
          in: query
          schema: { $ref: '#/components/schemas/JobStatus' }
        - name: limit
          in: query
          description: Page size.
          schema: { type: integer, minimum: 1, maximum: 100, default: 20 }
        - name: cursor
          in: query
          description: '`next_cursor` of the previous page (opaque).'
          schema: { type: string }
      responses:
        '200':
          description: One page of jobs (without their specs).
          content:
            application/json:
              schema: { $ref: '#/components/schemas/JobList' }
        '400': { $ref: '#/components/responses/BadRequest' }
        '422': { $ref: '#/components/responses/Unprocessable' }
        '500': { $ref: '#/components/responses/Internal' }
  /v1/jobs/{id}:
    parameters:
      - $ref: '#/components/parameters/JobId'
    get:
      tags: [jobs]
      operationId: getJob
      summary: A job's status, progress and spec
      responses:
        '200':
          description: The job resource.
          content:
            application/json:
              schema: { $ref: '#/components/schemas/Job' }
        '400': { $ref: '#/components/responses/BadRequest' }
        '404': { $ref: '#/components/responses/NotFound' }
        '500': { $ref: '#/components/responses/Internal' }
    delete:
      tags: [jobs]
      operationId: deleteJob
      summary: Delete a finished job and its results
      responses:
        '204': { description: Deleted. }
        '400': { $ref: '#/components/responses/BadRequest' }
        '404': { $ref: '#/components/responses/NotFound' }
        '409': { $ref: '#/components/responses/Conflict' }
        '500': { $ref: '#/components/responses/Internal' }
  /v1/jobs/{id}/cancel:
    parameters:
      - $ref: '#/components/parameters/JobId'
    post:
      tags: [jobs]
      operationId: cancelJob
      summary: Cancel a queued or running job
      description: |
        A queued job is cancelled at once; a running job stops at its
        solver's next progress report (within about a second) and is then
        `cancelled` (`cancel_requested` is true meanwhile).
      responses:
        '202':
          description: Cancelled, or asked to stop.
          headers:
            Location:
              description: URL of the job resource.
              schema: { type: string }
          content:
            application/json:
              schema: { $ref: '#/components/schemas/Job' }
        '400': { $ref: '#/components/responses/BadRequest' }
        '404': { $ref: '#/components/responses/NotFound' }
        '409': { $ref: '#/components/responses/Conflict' }
        '500': { $ref: '#/components/responses/Internal' }
  /v1/jobs/{id}/events:
    parameters:
      - $ref: '#/components/parameters/JobId'
    get:
      tags: [jobs]
      operationId: jobEvents
      summary: The job's status and progress, live (server-sent events)
      description: |
        A `text/event-stream`. Each event's `data` is the JSON object
        `{"status": ..., "progress": ...}` (as in the job resource).

        - `progress`: sent whenever the status or progress changed, at most
          four times a second; the first one is the state at connection.
        - `status`: sent once the job has succeeded, failed or been
          cancelled; then the stream ends. An end recorded by the process
          serving the stream (its own workers, or a cancel through it) is
          sent at once; one recorded by another process within a quarter
          of a second.
        - Comment lines (`:`) keep an idle connection open (every 15 s).
        - Event ids rise with every change of the job. A client that
          reconnects with `Last-Event-ID` gets only what changed since; if it
          already saw the final state the stream ends at once.

        It works whichever process runs the job (the API process reads the
        database), on SQLite and on PostgreSQL.
      parameters:
        - name: Last-Event-ID
          in: header
          required: false
          description: The id of the last event received (a reconnecting client).
          schema: { type: string }
      responses:
        '200':
          description: The event stream.
          content:
            text/event-stream:
              schema:
                type: string
                description: |
                  Server-sent events, for example
                  `event: progress`, `id: 7`, `data: {"status":"running","progress":0.42}`.
        '400': { $ref: '#/components/responses/BadRequest' }
        '404': { $ref: '#/components/responses/NotFound' }
        '500': { $ref: '#/components/responses/Internal' }
  /v1/jobs/{id}/results:
    parameters:
      - $ref: '#/components/parameters/JobId'
    get:
      tags: [results]
      operationId: getResults
      summary: Result index and summary of a succeeded job
      responses:
        '200':
          description: The result index.
          content:
            application/json:
              schema: { $ref: '#/components/schemas/ResultsIndex' }
        '400': { $ref: '#/components/responses/BadRequest' }
        '404': { $ref: '#/components/responses/NotFound' }
        '409': { $ref: '#/components/responses/Conflict' }
        '500': { $ref: '#/components/responses/Internal' }
  /v1/jobs/{id}/results/{series}:
    parameters:
      - $ref: '#/components/parameters/JobId'
      - name: series
        in: path
        required: true
        description: A name from the result index's `series`.
        schema: { type: string }
        example: bridge_displacement
    get:
      tags: [results]
      operationId: getSeries
      summary: One time history, as JSON or CSV
      description: |
        `from`/`to` keep the steps with `from <= t <= to`; `every` then keeps
        every k-th of those, starting with the first. CSV: a header
        `t,<label>,...` and one row per kept step.
      parameters:
        - name: format
          in: query
          description: In any case (`CSV` is `csv`).
          schema: { type: string, enum: [json, csv], default: json }
        - name: every
          in: query
          schema: { type: integer, minimum: 1, default: 1 }
        - name: from
          in: query
          description: s
          schema: { type: number }
        - name: to
          in: query
          description: s
          schema: { type: number }
      responses:
        '200':
          description: The series.
          content:
            application/json:
              schema: { $ref: '#/components/schemas/Series' }
            text/csv:
              schema: { type: string }
        '400': { $ref: '#/components/responses/BadRequest' }
        '404': { $ref: '#/components/responses/NotFound' }
        '409': { $ref: '#/components/responses/Conflict' }
        '422': { $ref: '#/components/responses/Unprocessable' }
        '500': { $ref: '#/components/responses/Internal' }
  /v1/jobs/{id}/envelopes:
    parameters:
      - $ref: '#/components/parameters/JobId'
    get:
      tags: [results]
      operationId: getEnvelopes
      summary: Probe, car and contact envelopes of a succeeded job
      responses:
        '200':
          description: The envelopes.
          content:
            application/json:
              schema: { $ref: '#/components/schemas/Envelopes' }
        '400': { $ref: '#/components/responses/BadRequest' }
        '404': { $ref: '#/components/responses/NotFound' }
        '409': { $ref: '#/components/responses/Conflict' }
        '500': { $ref: '#/components/responses/Internal' }
  /v1/jobs/{id}/sweep:
    parameters:
      - $ref: '#/components/parameters/JobId'
    get:
      tags: [results]
      operationId: getSweep
      summary: The report of a sweep job, from the runs finished so far
      description: |
        Any status: while the sweep runs, `rows` holds the runs finished so
        far (and the envelope, governing runs and verdicts over them); once
        it has succeeded, every run, and `results_run` names the run whose
        full time histories are the job's results (`/results`, `/plots`):
        the one governing the first failed check, else the deck
        acceleration's. Peaks are magnitudes over the probes (a beam: 7
        along each span; a plate: both rails every 1.5 m and the mid-span
        line). `?format=csv` gives `rows` as CSV: `train,speed_kmh` and the
        six quantities, an empty field where one does not apply. A
        single-run job is a 404.
      parameters:
        - name: format
          in: query
          description: In any case (`CSV` is `csv`).
          schema: { type: string, enum: [json, csv], default: json }
      responses:
        '200':
          description: The report.
          content:
            application/json:
              schema: { $ref: '#/components/schemas/SweepReport' }
            text/csv:
              schema: { type: string }
        '400': { $ref: '#/components/responses/BadRequest' }
        '404': { $ref: '#/components/responses/NotFound' }
        '422': { $ref: '#/components/responses/Unprocessable' }
        '500': { $ref: '#/components/responses/Internal' }
  /v1/jobs/{id}/plots/sweep.svg:
    parameters:
      - $ref: '#/components/parameters/JobId'
    get:
      tags: [plots]
      operationId: plotSweep
      summary: A sweep's peaks against speed, as SVG
      description: |
        Over the runs finished so far (any status): one curve per train, the
        envelope over the trains (under them, wide and pale), the limit of
        the check on that quantity (dashed red, when there is one) and the
        resonance speeds of the HSLM trains (dotted vertical lines). A
        quantity no run has (a carbody under moving forces, the twist of a
        beam) is a 422; a single-run job a 404.
      parameters:
        - name: quantity
          in: query
          schema:
            type: string
            enum: [max_deck_displacement, max_deck_acceleration, max_deck_twist, max_carbody_acceleration, min_contact_force, dynamic_factor]
            default: max_deck_acceleration
      responses:
        '200': { $ref: '#/components/responses/Svg' }
        '400': { $ref: '#/components/responses/BadRequest' }
        '404': { $ref: '#/components/responses/NotFound' }
        '422': { $ref: '#/components/responses/Unprocessable' }
        '500': { $ref: '#/components/responses/Internal' }
  /v1/jobs/{id}/plots/envelope.svg:
    parameters:
      - $ref: '#/components/parameters/JobId'
    get:
      tags: [plots]
      operationId: plotEnvelope
      summary: Envelopes of span 0 (across the width of a plate, along a beam), as SVG
      description: |
        Two panels, displacement above acceleration: the maximum and the
        minimum over time of each probe of span 0. A plate: the probes on
        the fullest line across the width (the mid-span line for the
        default probes), against the probe's `y`. A beam, which has no
        width: the probes along the span against `x`, through zero at both
        supports. Titled with the job's name (or id).
      responses:
        '200': { $ref: '#/components/responses/Svg' }
        '400': { $ref: '#/components/responses/BadRequest' }
        '404': { $ref: '#/components/responses/NotFound' }
        '409': { $ref: '#/components/responses/Conflict' }
        '422': { $ref: '#/components/responses/Unprocessable' }
        '500': { $ref: '#/components/responses/Internal' }
  /v1/jobs/{id}/plots/acceleration_map.svg:
    parameters:
      - $ref: '#/components/parameters/JobId'
    get:
      tags: [plots]
      operationId: plotAccelerationMap
      summary: Mid-span acceleration across the width against time, as SVG
      description: |
        A `y` × time map of `bridge_acceleration` at the probes on the
        fullest line across the width of span 0, on a diverging colour
        scale symmetric about zero. Needs probes at two or more positions
        across the width (a plate job's default probes): a beam job is a
        422.
      parameters:
        - $ref: '#/components/parameters/PlotFrom'
        - $ref: '#/components/parameters/PlotTo'
      responses:
        '200': { $ref: '#/components/responses/Svg' }
        '400': { $ref: '#/components/responses/BadRequest' }
        '404': { $ref: '#/components/responses/NotFound' }
        '409': { $ref: '#/components/responses/Conflict' }
        '422': { $ref: '#/components/responses/Unprocessable' }
        '500': { $ref: '#/components/responses/Internal' }
  /v1/jobs/{id}/plots/{file}:
    parameters:
      - $ref: '#/components/parameters/JobId'
      - name: file
        in: path
        required: true
        description: |
          `<series>.svg`, a name from the result index's `series` followed
          by `.svg`; a name without `.svg` is a 404. (`envelope.svg` and
          `acceleration_map.svg` are the plots above.)
        schema: { type: string }
        example: bridge_displacement.svg
    get:
      tags: [plots]
      operationId: plotSeries
      summary: Time history of one series, as SVG
      description: |
        One curve (`<path class="series">`) per chosen column against time,
        the vertical axis titled with the series' quantity and unit, a
        legend of the column labels, titled with the job's name (or id).
        A series without columns (`carbody_acceleration` of a moving-force
        train) has nothing to draw: a 422 `unplottable` problem.
      parameters:
        - name: columns
          in: query
          description: Comma-separated column indices (from 0); all columns when absent.
          schema: { type: string, pattern: '^[0-9]+(,[0-9]+)*$' }
          example: '0,2'
        - $ref: '#/components/parameters/PlotFrom'
        - $ref: '#/components/parameters/PlotTo'
      responses:
        '200': { $ref: '#/components/responses/Svg' }
        '400': { $ref: '#/components/responses/BadRequest' }
        '404': { $ref: '#/components/responses/NotFound' }
        '409': { $ref: '#/components/responses/Conflict' }
        '422': { $ref: '#/components/responses/Unprocessable' }
        '500': { $ref: '#/components/responses/Internal' }
  /v1/trains:
    get:
      tags: [trains]
      operationId: listTrains
      summary: The train presets
      responses:
        '200':
          description: Every preset, in order.
          content:
            application/json:
              schema:
                type: object
                required: [trains]
                properties:
                  trains:
                    type: array
                    items: { $ref: '#/components/schemas/TrainPresetSummary' }
  /v1/trains/{name}:
    parameters:
      - name: name
        in: path
        required: true
        schema: { type: string }
    get:
      tags: [trains]
      operationId: getTrain
      summary: One train preset in full
      responses:
        '200':
          description: The preset.
          content:
            application/json:
              schema: { $ref: '#/components/schemas/TrainPreset' }
        '404': { $ref: '#/components/responses/NotFound' }
  /healthz:
    get:
      tags: [service]
      operationId: health
      summary: 200 when the store answers, with its size and the queue's depth
      responses:
        '200':
          description: Healthy.
          content:
            application/json:
              schema:
                type: object
                required: [status, database, queue]
                properties:
                  status: { type: string, enum: [ok] }
                  database:
                    type: object
                    required: [backend, size_bytes]
                    properties:
                      backend: { type: string, enum: [sqlite, postgres] }
                      size_bytes:
                        type: integer
                        minimum: 0
                        description: |
                          Bytes the database takes: SQLite `page_count *
                          page_size` (free pages included: SQLite reuses them,
                          the file does not shrink), PostgreSQL
                          `pg_database_size`. Finished jobs can be deleted
                          after some days with `--retention-days`.
                  queue:
                    type: object
                    required: [queued, running]
                    properties:
                      queued: { type: integer, minimum: 0, description: Jobs waiting for a worker. }
                      running: { type: integer, minimum: 0, description: Jobs held by a worker (under a lease). }
        '503': { $ref: '#/components/responses/Unavailable' }
  /openapi.yaml:
    get:
      tags: [service]
      operationId: openapi
      summary: This document
      responses:
        '200':
          description: The OpenAPI document the server implements.
          content:
            application/yaml:
              schema:
                type: object
                description: An OpenAPI 3 document.
                required: [openapi, info, paths]
  /:
    get:
      tags: [page]
      operationId: page
      summary: The web page (submit jobs, follow them, look at their plots)
      responses:
        '200':
          description: The page; it loads `/app.js` and `/style.css`.
          content:
            text/html:
              schema: { type: string }
  /app.js:
    get:
      tags: [page]
      operationId: pageScript
      summary: The page's script
      responses:
        '200':
          description: JavaScript.
          content:
            text/javascript:
              schema: { type: string }
  /style.css:
    get:
      tags: [page]
      operationId: pageStyle
      summary: The page's style sheet
      responses:
        '200':
          description: CSS.
          content:
            text/css:
              schema: { type: string }
components:
  parameters:
    JobId:
      name: id
      in: path
      required: true
      description: Job id (UUID); anything else is a 400.
      schema: { type: string, format: uuid }
    PlotFrom:
      name: from
      in: query
      description: Start of the time window, s (the run's start when absent); must be before `to`.
      schema: { type: number }
    PlotTo:
      name: to
      in: query
      description: End of the time window, s (the run's end when absent).
      schema: { type: number }
  responses:
    Svg:
      description: The plot.
      content:
        image/svg+xml:
          schema: { type: string }
    BadRequest:
      description: |
        Malformed JSON body, malformed path parameter, or a query parameter
        the operation does not take or given twice (unknown parameters are
        refused, not ignored).
      content:
        application/problem+json:
          schema: { $ref: '#/components/schemas/Problem' }
    NotFound:
      description: No such job, series or resource.
      content:
        application/problem+json:
          schema: { $ref: '#/components/schemas/Problem' }
    Conflict:
      description: |
        The request does not fit the job's state: cancel of a finished job,
        delete of a queued or running job, results of a job that has not
        succeeded.
      content:
        application/problem+json:
          schema: { $ref: '#/components/schemas/Problem' }
    UnsupportedMediaType:
      description: A body not sent as `application/json`.
      content:
        application/problem+json:
          schema: { $ref: '#/components/schemas/Problem' }
    PayloadTooLarge:
      description: Body larger than the server's limit (8 MiB by default).
      content:
        application/problem+json:
          schema: { $ref: '#/components/schemas/Problem' }
    Unprocessable:
      description: |
        A well-formed spec that fails validation (with `errors`), a query
        parameter value that does not parse or is out of range (an unknown plot column, a time window that is not
        an interval or holds no samples), or a plot the job's results
        cannot give (an acceleration map of a beam job).
      content:
        application/problem+json:
          schema: { $ref: '#/components/schemas/Problem' }
    Unavailable:
      description: The store does not answer.
      content:
        application/problem+json:
          schema: { $ref: '#/components/schemas/Problem' }
    Internal:
      description: A server fault; details are logged, not returned.
      content:
        application/problem+json:
          schema: { $ref: '#/components/schemas/Problem' }
  schemas:
    Problem:
      type: object
      description: RFC 9457 problem details.
      required: [type, title, status, detail]
      properties:
        type: { type: string, example: 'urn:tbis:problem:invalid-spec' }
        title: { type: string }
        status: { type: integer }
        detail: { type: string }
        errors:
          type: array
          description: Present for an invalid spec.
          items:
            type: object
            required: [pointer, detail]
            properties:
              pointer: { type: string, example: /bridge/plate/nodes_x }
              detail: { type: string, example: must be >= 4 }
    JobStatus:
      type: string
      enum: [queued, running, succeeded, failed, cancelled]
    JobError:
      type: object
      nullable: true
      required: [title, detail]
      properties:
        title: { type: string }
        detail: { type: string }
    Job:
      type: object
      required: [id, status, progress, created_at, started_at, finished_at, attempts, cancel_requested, error, spec, warnings]
      properties:
        id: { type: string, format: uuid }
        name: { type: string, description: 'spec.name, when given' }
        status: { $ref: '#/components/schemas/JobStatus' }
        progress: { type: number, minimum: 0, maximum: 1 }
        created_at: { type: string, format: date-time }
        started_at: { type: string, format: date-time, nullable: true }
        finished_at: { type: string, format: date-time, nullable: true }
        attempts:
          type: integer
          minimum: 0
          description: Claims so far (more than one after a worker died while running it and its lease expired; 3 such claims fail the job).
        cancel_requested: { type: boolean }
        error: { $ref: '#/components/schemas/JobError' }
        sweep: { $ref: '#/components/schemas/SweepRuns' }
        spec: { $ref: '#/components/schemas/SpecAsRun' }
        warnings:
          type: array
          description: Values of the spec that run but are outside engineering ranges (the same list as the results').
          items: { $ref: '#/components/schemas/Warning' }
    JobSummary:
      type: object
      description: A job in a list (the job resource without `spec`).
      required: [id, status, progress, created_at, started_at, finished_at, attempts, cancel_requested, error]
      properties:
        id: { type: string, format: uuid }
        name: { type: string }
        status: { $ref: '#/components/schemas/JobStatus' }
        progress: { type: number, minimum: 0, maximum: 1 }
        created_at: { type: string, format: date-time }
        started_at: { type: string, format: date-time, nullable: true }
        finished_at: { type: string, format: date-time, nullable: true }
        attempts: { type: integer, minimum: 0 }
        cancel_requested: { type: boolean }
        error: { $ref: '#/components/schemas/JobError' }
        sweep: { $ref: '#/components/schemas/SweepRuns' }
    SweepRuns:
      type: object
      description: A sweep job's runs (absent for a single run); `progress` is `runs_done / runs`.
      required: [runs, runs_done]
      properties:
        runs: { type: integer, minimum: 1, description: 'Every train at every speed, plus one static crawl per train.' }
        runs_done: { type: integer, minimum: 0 }
        eta_seconds: { type: number, nullable: true, minimum: 0, description: 'Seconds until the last run is done at the pace so far (null unless running with a run done).' }
    SweepRow:
      type: object
      description: The peaks of one run (magnitudes over the probes); null where a quantity does not apply.
      required: [train, speed_kmh, max_deck_displacement, max_deck_acceleration, max_deck_twist, max_carbody_acceleration, min_contact_force, dynamic_factor]
      properties:
        train: { type: string }
        speed_kmh: { type: number, x-unit: km/h }
        max_deck_displacement: { type: number, x-unit: m }
        max_deck_acceleration: { type: number, x-unit: m/s^2, description: 'Low-passed (zero phase) at the EN band max(30 Hz, 1.5 f1, f3).' }
        max_deck_twist: { type: number, nullable: true, x-unit: m, description: 'Over 3 m between the two rails; plate decks only.' }
        max_carbody_acceleration: { type: number, nullable: true, x-unit: m/s^2, description: Sprung trains only. }
        min_contact_force: { type: number, nullable: true, x-unit: N, description: Sprung trains only. }
        dynamic_factor: { type: number, nullable: true, description: "phi'_dyn of the displacement against the same train's static response (its static crawl; exact for moving forces on the modal solver), null until that crawl is done." }
    SweepEnvelopeRow:
      type: object
      description: The most adverse value over trains at one speed (the minimum for `min_contact_force`).
      required: [speed_kmh]
      properties:
        speed_kmh: { type: number, x-unit: km/h }
        max_deck_displacement: { type: number, nullable: true }
        max_deck_acceleration: { type: number, nullable: true }
        max_deck_twist: { type: number, nullable: true }
        max_carbody_acceleration: { type: number, nullable: true }
        min_contact_force: { type: number, nullable: true }
        dynamic_factor: { type: number, nullable: true }
    SweepCheck:
      type: object
      required: [check, value, limit, passed, train, speed_kmh, clause, confirmed]
      properties:
        check: { type: string, enum: [deck_acceleration, deck_twist, carbody_acceleration, damping] }
        quantity: { type: string, description: 'The row quantity compared (absent for `damping`).' }
        value: { type: number }
        limit: { type: number }
        passed: { type: boolean }
        train: { type: string, nullable: true, description: The governing train (null for `damping`). }
        speed_kmh: { type: number, nullable: true }
        clause: { type: string }
        confirmed: { type: boolean, description: 'false: the rule is not confirmed against a public copy of the standard (docs/DESIGN-CHECKS.md tags it [R]).' }
    SweepReport:
      type: object
      required: [runs, runs_done, results_run, rows, envelope, resonances, governing, checks]
      properties:
        runs: { type: integer, minimum: 1 }
        runs_done: { type: integer, minimum: 0 }
        results_run:
          type: object
          nullable: true
          description: The run the job's results hold (null until the sweep has succeeded).
          required: [check, train, speed_kmh]
          properties:
            check: { type: string }
            train: { type: string }
            speed_kmh: { type: number }
        rows:
          type: array
          items: { $ref: '#/components/schemas/SweepRow' }
        envelope:
          type: array
          items: { $ref: '#/components/schemas/SweepEnvelopeRow' }
        resonances:
          type: array
          description: 'v_i = n0 D / i (i = 1..4) inside the speed range, for each HSLM train; n0 the first frequency of the span.'
          items:
            type: object
            required: [train, i, speed_kmh]
            properties:
              train: { type: string }
              i: { type: integer, minimum: 1 }
              speed_kmh: { type: number }
        governing:
          type: object
          description: The governing run of each quantity, by quantity name.
          additionalProperties:
            type: object
            required: [train, speed_kmh, value]
            properties:
              train: { type: string }
              speed_kmh: { type: number }
              value: { type: number }
        checks:
          type: array
          items: { $ref: '#/components/schemas/SweepCheck' }
        design:
          allOf:
            - $ref: '#/components/schemas/DesignSummary'
          nullable: true
          description: Null without `design`, or before a run has given `n0`; absent from sweeps that succeeded before it was added.
    DesignSummary:
      type: object
      description: |
        What the design rules say of the deck besides the verdicts: whether
        EN 1991-2 asks for a dynamic analysis, the track irregularity
        allowance and the dynamic enhancement of the static effects, and the
        comfort level of the sprung trains.
      required: [n0_hz, dynamic_analysis, irregularity_allowance, dynamic_enhancement, comfort]
      properties:
        n0_hz: { type: number, description: The span's first frequency, Hz. }
        dynamic_analysis: { $ref: '#/components/schemas/DynamicAnalysisVerdict' }
        irregularity_allowance:
          type: object
          description: "phi'' of EN 1991-2:2003 Annex C, with the span as the determinant length and the line speed."
          required: [value, clause, confirmed]
          properties:
            value: { type: number, minimum: 0 }
            clause: { type: string }
            confirmed: { type: boolean }
        dynamic_enhancement:
          allOf:
            - $ref: '#/components/schemas/RuleAtRun'
          nullable: true
          description: "1 + phi'_dyn + phi''/2 (EN 1991-2:2003 6.4.6.5(3)) at the sweep's largest phi'_dyn, the factor on the trains' static effects; null before a dynamic factor is known."
        comfort:
          allOf:
            - $ref: '#/components/schemas/RuleAtRun'
          nullable: true
          description: 'The comfort level (EN 1990 A2:2005 A2.4.4.3, Table A2.9) the largest carbody acceleration (m/s^2) reaches, in `level`; null without sprung trains.'
    DynamicAnalysisVerdict:
      type: object
      description: 'EN 1991-2:2003 6.4.4, Figs. 6.9 and 6.10: above 200 km/h always required; up to it, required when n0 lies outside the Fig. 6.10 limits or the span outside 4–100 m.'
      required: [required, reason, n0_limits_hz, clause, confirmed]
      properties:
        required: { type: boolean }
        reason: { type: string, enum: [required_by_speed, required_outside_figure, required_by_frequency, not_required] }
        n0_limits_hz:
          type: array
          nullable: true
          description: '[lower, upper] limits of n0, Hz; null outside 4–100 m.'
          items: { type: number }
          minItems: 2
          maxItems: 2
        clause: { type: string }
        confirmed: { type: boolean }
    RuleAtRun:
      type: object
      description: A rule applied to the peak of its governing run.
      required: [value, train, speed_kmh, clause, confirmed]
      properties:
        level: { type: string, enum: [very_good, good, acceptable, insufficient], description: The comfort level reached; comfort only. }
        value: { type: number }
        train: { type: string }
        speed_kmh: { type: number }
        clause: { type: string }
        confirmed: { type: boolean }
    JobList:
      type: object
      required: [jobs, next_cursor]
      properties:
        jobs:
          type: array
          items: { $ref: '#/components/schemas/JobSummary' }
        next_cursor: { type: string, nullable: true }
    JobSpec:
      type: object
      description: |
        The job document (API.md, "Job spec"). Everything but `bridge.model`
        has a default (`default` of each field: the paper's numerical
        example); `x-unit` is each quantity's unit, `minimum`/`maximum` the
        range validation accepts (a value outside is a 422 with a pointer).
        Values inside the range but outside engineering practice run with
        `warnings` on the job. Objects only: an array in place of an object
        is a 422.
      required: [bridge]
      additionalProperties: false
      properties:
        name: { type: string, maxLength: 200, description: A label for the job. }
        bridge: { $ref: '#/components/schemas/Bridge' }
        track: { $ref: '#/components/schemas/Track' }
        train: { $ref: '#/components/schemas/Train' }
        irregularity: { $ref: '#/components/schemas/Irregularity' }
        analysis: { $ref: '#/components/schemas/Analysis' }
        outputs: { $ref: '#/components/schemas/Outputs' }
        sweep: { $ref: '#/components/schemas/Sweep' }
        design: { $ref: '#/components/schemas/Design' }
    SpecAsRun:
      description: |
        The spec a job runs: its JobSpec with every default filled in and
        normalised (`bridge.thickness` set and `width_thickness_ratio`
        absent, `train.cars` an explicit list of cars with every parameter,
        `analysis.dt` set and `dx` absent (a sweep keeps `dx`), moving-force
        axles sorted by offset, a preset expanded). Submitting it again runs
        the same job.
      allOf:
        - $ref: '#/components/schemas/JobSpec'
    Bridge:
      type: object
      description: '`spans` identical simply supported spans.'
      required: [model]
      additionalProperties: false
      properties:
        model: { type: string, enum: [plate, beam], description: 'Reissner–Mindlin RPIM plate or Euler–Bernoulli beam.' }
        spans: { type: integer, minimum: 1, maximum: 10, default: 1 }
        span_length: { type: number, exclusiveMinimum: true, minimum: 0, default: 32, x-unit: m }
        width: { type: number, exclusiveMinimum: true, minimum: 0, default: 13, x-unit: m }
        thickness:
          type: number
          exclusiveMinimum: true
          minimum: 0
          default: 2.6
          x-unit: m
          description: Deck thickness; give it or `width_thickness_ratio`, not both.
        width_thickness_ratio:
          type: number
          exclusiveMinimum: true
          minimum: 0
          description: '`width / thickness`, instead of `thickness`.'
        youngs_modulus:
          type: number
          minimum: 1000000
          default: 34510000000
          x-unit: Pa
          description: Below 1e6 Pa is refused as a modulus in GPa or MPa typed as Pa.
        poisson_ratio: { type: number, minimum: 0, maximum: 0.5, exclusiveMaximum: true, default: 0.2 }
        density:
          type: number
          minimum: 10
          default: 2650
          x-unit: kg/m^3
          description: Below 10 kg/m^3 is refused as a density in t/m^3 typed as kg/m^3.
        damping_ratio:
          type: number
          minimum: 0
          maximum: 1
          exclusiveMaximum: true
          default: 0.05
          description: Damping ratio; where it applies is `damping_model`.
        damping_model:
          type: string
          enum: [rayleigh, modal]
          default: rayleigh
          description: '`rayleigh`: `C = a M + b K` with `damping_ratio` at the two lowest modes (both solvers). `modal`: `damping_ratio` in every mode, as EN 1991-2 Table 6.6 prescribes; only with `analysis.solver: modal` (422 with `direct`, which has no such damping matrix).'
        plate: { $ref: '#/components/schemas/PlateDiscretisation' }
        beam: { $ref: '#/components/schemas/BeamDiscretisation' }
    PlateDiscretisation:
      type: object
      description: 'The RPIM plate: nodes_x * nodes_y <= 10000 nodes per span.'
      additionalProperties: false
      properties:
        nodes_x: { type: integer, minimum: 4, default: 65, description: Nodes along the span. }
        nodes_y: { type: integer, minimum: 3, default: 27, description: Nodes across the width. }
        support_factor: { type: number, minimum: 1.5, maximum: 4, default: 2.4, description: Support half-size in nodal spacings. }
        rbf_alpha: { type: number, exclusiveMinimum: true, minimum: 0, default: 1 }
        rbf_q: { type: number, exclusiveMinimum: true, minimum: 0, default: 1.03, description: Not an integer. }
        gauss_points: { type: integer, minimum: 1, maximum: 8, default: 4, description: Per direction per background cell. }
        shear_integration:
          type: string
          enum: [full, reduced]
          default: full
          description: '`reduced`: the shear term with one Gauss point per background cell (bending keeps gauss_points, which must then be >= 2), against shear locking of thin decks.'
    BeamDiscretisation:
      type: object
      additionalProperties: false
      properties:
        elements_per_span: { type: integer, minimum: 2, maximum: 2000, default: 64, description: Hermite elements. }
    Track:
      type: object
      additionalProperties: false
      properties:
        rail_y:
          type: array
          description: Lateral positions of the left and right contact lines, each in [0, width].
          minItems: 2
          maxItems: 2
          items: { type: number, minimum: 0 }
          default: [2.5, 4]
          x-unit: m
    Train:
      description: >-
        `kind`: sprung (the default when absent), moving_forces or preset, with that kind's
        fields. The spec as run holds a preset expanded into its axles or cars. Not allowed
        with `sweep`.
      oneOf:
        - $ref: '#/components/schemas/SprungTrain'
        - $ref: '#/components/schemas/MovingForcesTrain'
        - $ref: '#/components/schemas/PresetTrain'
    SprungTrain:
      type: object
      description: The paper's 6-DOF cars.
      additionalProperties: false
      properties:
        kind: { type: string, enum: [sprung], default: sprung }
        cars:
          description: A paper formation by count (motor + trailers + motor; one motor car for 1), or a list of cars.
          default: 4
          oneOf:
            - type: integer
              minimum: 1
              maximum: 30
            - type: array
              minItems: 1
              maxItems: 30
              items: { $ref: '#/components/schemas/Car' }
        car_length:
          type: number
          exclusiveMinimum: true
          minimum: 0
          default: 25
          x-unit: m
          description: Between the same points of consecutive cars; at least 2 (l_c + l_t) of every car.
        speed_kmh: { type: number, exclusiveMinimum: true, minimum: 0, maximum: 1000, default: 300, x-unit: km/h }
    Car:
      type: object
      description: A preset (`type`, trailer when absent) with any of its parameters overridden (paper Table 2).
      additionalProperties: false
      properties:
        type: { type: string, enum: [motor, trailer] }
        m_c: { type: number, exclusiveMinimum: true, minimum: 0, x-unit: kg, description: Carbody mass. }
        j_c: { type: number, exclusiveMinimum: true, minimum: 0, x-unit: kg m^2, description: Carbody pitch inertia. }
        m_t: { type: number, exclusiveMinimum: true, minimum: 0, x-unit: kg, description: Bogie mass. }
        j_t: { type: number, exclusiveMinimum: true, minimum: 0, x-unit: kg m^2, description: Bogie pitch inertia. }
        m_w: { type: number, exclusiveMinimum: true, minimum: 0, x-unit: kg, description: Wheelset mass. }
        k_s: { type: number, exclusiveMinimum: true, minimum: 0, x-unit: N/m, description: Secondary suspension stiffness. }
        c_s: { type: number, minimum: 0, x-unit: N s/m, description: Secondary suspension damping. }
        k_p: { type: number, exclusiveMinimum: true, minimum: 0, x-unit: N/m, description: Primary suspension stiffness. }
        c_p: { type: number, minimum: 0, x-unit: N s/m, description: Primary suspension damping. }
        l_c: { type: number, exclusiveMinimum: true, minimum: 0, x-unit: m, description: Half the bogie spacing. }
        l_t: { type: number, exclusiveMinimum: true, minimum: 0, x-unit: m, description: Half the wheelbase (< l_c). }
    MovingForcesTrain:
      type: object
      description: Constant axle forces.
      required: [kind, axles]
      additionalProperties: false
      properties:
        kind: { type: string, enum: [moving_forces] }
        speed_kmh: { type: number, exclusiveMinimum: true, minimum: 0, maximum: 1000, default: 300, x-unit: km/h }
        axles:
          type: array
          minItems: 1
          maxItems: 200
          items: { $ref: '#/components/schemas/Axle' }
    PresetTrain:
      type: object
      description: A train preset (`GET /v1/trains`).
      required: [kind, name]
      additionalProperties: false
      properties:
        kind: { type: string, enum: [preset] }
        name:
          type: string
          enum: [HSLM-A1, HSLM-A2, HSLM-A3, HSLM-A4, HSLM-A5, HSLM-A6, HSLM-A7, HSLM-A8, HSLM-A9, HSLM-A10, ICE2, Talgo-350, ICE3, Shinkansen-300]
        speed_kmh: { type: number, exclusiveMinimum: true, minimum: 0, maximum: 1000, default: 300, x-unit: km/h }
    Axle:
      type: object
      required: [offset, force]
      additionalProperties: false
      properties:
        offset: { type: number, minimum: 0, x-unit: m, description: Behind the first axle (the smallest offset is 0). }
        force: { type: number, x-unit: N, description: Downward. }
    Irregularity:
      description: |
        `kind`: german (the default when absent), none, harmonic or profile,
        with that kind's fields. Every kind's profile must cover every wheel
        for the whole run.
      oneOf:
        - $ref: '#/components/schemas/GermanIrregularity'
        - $ref: '#/components/schemas/NoIrregularity'
        - $ref: '#/components/schemas/HarmonicIrregularity'
        - $ref: '#/components/schemas/ProfileIrregularity'
    GermanIrregularity:
      type: object
      description: >-
        The German vertical spectrum S(O) = A_v O_c^2 / ((O^2 + O_r^2)(O^2 + O_c^2))
        (the published form, with the O_c^2 factor the paper's Eq. 61 omits), low A_v = 4.032e-7,
        high 1.080e-6, O_r = 0.0206, O_c = 0.8246 rad/m, by the trigonometric series over `bands`
        equal bands of [omega_min, omega_max]; phases from ChaCha20 (seed_from_u64(seed); stream 0
        for the left or both rails, 1 for an independent right rail), stable across releases.
        The profile of `length` m is centred on the bridge.
      additionalProperties: false
      properties:
        kind: { type: string, enum: [german], default: german }
        level: { type: string, enum: [low, high], default: low }
        seed: { type: integer, minimum: 0, default: 1 }
        length: { type: number, exclusiveMinimum: true, minimum: 0, default: 1000, x-unit: m }
        omega_min: { type: number, exclusiveMinimum: true, minimum: 0, default: 0.05, x-unit: rad/m }
        omega_max: { type: number, exclusiveMinimum: true, minimum: 0, default: 0.3, x-unit: rad/m, description: Greater than omega_min. }
        bands: { type: integer, minimum: 1, maximum: 20000, default: 1000 }
        rails: { type: string, enum: [identical, independent], default: identical }
        modulation:
          allOf:
            - $ref: '#/components/schemas/Modulation'
          nullable: true
          description: 'Absent: {c: 0.7, transition: 20} (the fields'' defaults); `null` for none.'
    NoIrregularity:
      type: object
      description: A smooth track.
      required: [kind]
      additionalProperties: false
      properties:
        kind: { type: string, enum: [none] }
    HarmonicIrregularity:
      type: object
      description: amplitude cos(2 pi x / wavelength + phase) on both rails.
      required: [kind]
      additionalProperties: false
      properties:
        kind: { type: string, enum: [harmonic] }
        amplitude: { type: number, minimum: 0, maximum: 0.1, default: 0.001, x-unit: m }
        wavelength: { type: number, exclusiveMinimum: true, minimum: 0, default: 20, x-unit: m }
        phase: { type: number, default: 0, x-unit: rad }
        modulation:
          allOf:
            - $ref: '#/components/schemas/Modulation'
          nullable: true
          default: null
    ProfileIrregularity:
      type: object
      description: Measured samples values[i] at start + i spacing on both rails, a natural cubic spline between them.
      required: [kind, values]
      additionalProperties: false
      properties:
        kind: { type: string, enum: [profile] }
        start: { type: number, default: -200, x-unit: m }
        spacing: { type: number, exclusiveMinimum: true, minimum: 0, default: 0.25, x-unit: m }
        values:
          type: array
          minItems: 4
          items: { type: number }
          x-unit: m
        modulation:
          allOf:
            - $ref: '#/components/schemas/Modulation'
          nullable: true
          default: null
    Modulation:
      type: object
      description: 'Paper Eq. (63): sqrt(c) on the bridge, half-sine transitions of `transition` m.'
      additionalProperties: false
      properties:
        c: { type: number, minimum: 0, maximum: 1, default: 0.7 }
        transition: { type: number, exclusiveMinimum: true, minimum: 0, default: 20, x-unit: m }
    Analysis:
      type: object
      description: The time grid and Newmark's parameters.
      additionalProperties: false
      properties:
        dx:
          type: number
          exclusiveMinimum: true
          minimum: 0
          default: 0.05
          x-unit: m
          description: Distance travelled per step; give it or `dt`, not both.
        dt: { type: number, exclusiveMinimum: true, minimum: 0, x-unit: s, description: Time step, instead of `dx`. }
        lead_in: { type: number, minimum: 0, default: 150, x-unit: m, description: Before the bridge, where the first axle starts. }
        lead_out: { type: number, minimum: 0, default: 150, x-unit: m, description: Past the bridge, where the last axle ends. }
        tail: { type: number, minimum: 0, default: 0, x-unit: s, description: Free vibration after the lead-out. }
        newmark_beta:
          type: number
          minimum: 0.25
          maximum: 0.5
          default: 0.25
          description: 'In [(gamma + 1/2)^2 / 4, 1/2] (unconditional stability); the minimum is that of gamma = 1/2.'
        newmark_gamma: { type: number, minimum: 0.5, default: 0.5 }
        solver:
          type: string
          enum: [direct, modal]
          default: direct
          description: '`direct`: every bridge DOF integrated, the span''s effective matrix factored once per run (the reference). `modal`: the lowest modes of a span (see `modal`) and the quasi-static residual flexibility of the modes above (`results.modal.residual_flexibility`): in the deflection under the wheels and at the probes, and as the convective acceleration of the residual bowl a wheel carries along. Deck accelerations and contact forces cover the band up to the highest mode kept (`results.modal.acceleration_band_hz`); within it they agree with `direct` on the paper''s beam and plate (deck accelerations within 2 %, contact forces within 1 % of their dynamic part). Much faster, and its deck is reused across speeds; choose `direct` to check a modal result or when content above the band matters.'
        modal:
          type: object
          additionalProperties: false
          description: Which modes `modal` keeps; at most one field. Neither keeps every mode up to 100 Hz.
          properties:
            max_frequency_hz: { type: number, exclusiveMinimum: true, minimum: 0, description: 'Every mode up to this frequency (at least the lowest).' }
            modes: { type: integer, minimum: 1, maximum: 500, description: The lowest this many modes. }
    Outputs:
      type: object
      additionalProperties: false
      properties:
        probes:
          type: array
          description: Where displacement and acceleration are recorded; absent for the mid-span line of every span.
          minItems: 1
          maxItems: 200
          items: { $ref: '#/components/schemas/Probe' }
        every: { type: integer, minimum: 1, default: 1, description: Keep every k-th step. }
    Warning:
      type: object
      description: A value that runs but is outside engineering ranges, or a time step too coarse for the deck accelerations.
      required: [pointer, detail]
      properties:
        pointer: { type: string, description: 'JSON Pointer into the spec as run.', example: /bridge/youngs_modulus }
        detail: { type: string }
    Sweep:
      type: object
      description: >-
        Every train of `trains` at every speed of `speeds_kmh` (docs/design-check-api.md).
        Each run is a single-run spec validated as one; size limits count every run
        (at most 30 trains, 400 speeds, 2,000 runs, 1e11 bridge DOFs x steps in all).
        Normalised: `speeds_kmh` a list, every train expanded and labelled, `analysis.dx` kept.
      required: [trains]
      additionalProperties: false
      properties:
        trains:
          type: array
          minItems: 1
          items:
            type: object
            description: A train of any kind without `speed_kmh`, and an optional `label` (default the preset name, else `train N`).
            properties:
              kind: { type: string, enum: [sprung, moving_forces, preset] }
              label: { type: string }
        speeds_kmh:
          description: km/h; absent with `design`, 144 km/h to 1.2 x line speed in 5 km/h steps.
          oneOf:
            - type: array
              items: { type: number }
            - type: object
              required: [from, to, step]
              additionalProperties: false
              properties:
                from: { type: number }
                to: { type: number }
                step: { type: number }
    Design:
      type: object
      description: >-
        Inputs of the design check's verdicts (needs `sweep`). Rules and sources:
        docs/DESIGN-CHECKS.md; a rule set names its edition.
      required: [line_speed_kmh]
      additionalProperties: false
      properties:
        track:
          type: string
          enum: [ballasted, direct_fastening]
          description: 'Deck acceleration limit 3.5 m/s^2 (ballasted) or 5 m/s^2 (direct fastening, unverified).'
        line_speed_kmh: { type: number }
        bridge_type:
          type: string
          enum: [steel_composite, prestressed_concrete, reinforced_concrete]
          description: EN 1991-2 Table 6.6 damping lower bound (reinforced_concrete includes filler beams).
        edition: { type: string, enum: ['EN 1991-2:2003'] }
    TrainPresetSummary:
      type: object
      required: [name, kind, axle_count, length, total_load, source]
      properties:
        name: { type: string }
        kind: { type: string, enum: [moving_forces, sprung] }
        axle_count: { type: integer }
        length: { type: number, description: m, first to last axle }
        total_load: { type: number, description: N, sum of the static axle loads }
        source: { type: string }
    TrainPreset:
      allOf:
        - $ref: '#/components/schemas/TrainPresetSummary'
        - type: object
          required: [axles]
          properties:
            axles:
              type: array
              description: Moving forces as a spec gives them; for sprung presets the derived axle positions and static axle loads.
              items:
                type: object
                required: [offset, force]
                properties:
                  offset: { type: number, description: m behind the first axle }
                  force: { type: number, description: N }
            coach_length: { type: number, description: 'HSLM-A only: D, m (resonance speeds n0 D / i)' }
            car_length: { type: number, description: 'sprung only, m' }
            cars:
              type: array
              description: sprung only; every parameter of each car, as a spec takes them.
              items: { type: object }
    Probe:
      type: object
      required: [span, x, y]
      additionalProperties: false
      properties:
        span: { type: integer, minimum: 0, description: 'From 0; less than `spans`.' }
        x: { type: number, minimum: 0, x-unit: m, description: From the start of the span; at most span_length. }
        y: { type: number, minimum: 0, x-unit: m, description: Across the deck; at most width. }
    ResultsIndex:
      type: object
      required: [steps, dt, every, frequencies_hz, rayleigh, series, summary, timing, warnings]
      properties:
        warnings:
          type: array
          description: The job's warnings.
          items: { $ref: '#/components/schemas/Warning' }
        steps: { type: integer }
        dt: { type: number }
        every: { type: integer }
        frequencies_hz:
          type: array
          items: { type: number }
        rayleigh:
          type: object
          required: [a, b]
          properties:
            a: { type: number }
            b: { type: number }
        modal:
          type: object
          description: What a `modal` run kept; absent for `direct`.
          required: [modes, frequencies_hz, acceleration_band_hz, residual_flexibility]
          properties:
            modes: { type: integer, description: Modes kept per span. }
            frequencies_hz:
              type: array
              items: { type: number }
            acceleration_band_hz: { type: number, description: 'Bridge accelerations and contact forces cover [0, this] Hz: the highest mode kept. Compare them with a `direct` run low-passed at this frequency.' }
            residual_flexibility: { type: boolean, description: 'Whether the quasi-static flexibility of the modes left out is in the displacements, the wheel–rail coupling and (its convective part) the accelerations; true for jobs.' }
        series:
          type: array
          items: { type: string }
        summary:
          type: object
          description: |
            Peak values over every step (not only the kept ones). The contact
            values describe the crossing: a contact point counts while it is
            on a span; the `_whole_run` values include the lead-in and
            lead-out.
          additionalProperties: true
          properties:
            min_bridge_displacement: { type: number }
            max_bridge_displacement: { type: number }
            max_abs_bridge_acceleration: { type: number }
            max_abs_carbody_acceleration: { type: number, nullable: true }
            min_contact_force:
              type: number
              description: Smallest contact force (static plus dynamic) of a wheel on the bridge, N.
            max_contact_force:
              type: number
              description: Largest contact force of a wheel on the bridge, N.
            max_unloading_ratio:
              type: number
              description: Largest wheel load reduction (P - Q) / P of a wheel on the bridge.
            min_contact_force_whole_run:
              type: number
              description: Smallest contact force over the whole run, on the bridge or off, N.
            max_contact_force_whole_run:
              type: number
              description: Largest contact force over the whole run, N.
            max_unloading_ratio_whole_run:
              type: number
              description: Largest (P - Q) / P over the whole run.
            contact_loss:
              type: object
              nullable: true
              description: |
                Wheel lift-off: some contact force was <= 0 (the linear contact
                spring then holds the wheel to the rail, so the results past
                `first_t` overstate the contact). `null` when every wheel
                stayed on the rail.
              required: [steps, contacts, first_t, first_contact, first_on_bridge]
              properties:
                steps:
                  type: integer
                  description: Steps at which at least one contact force was <= 0.
                contacts:
                  type: integer
                  description: Contact points whose force was <= 0 at least once.
                first_t:
                  type: number
                  description: First time a contact force was <= 0, s.
                first_contact:
                  type: string
                  description: That contact point, as labelled in the `contact_force` series.
                  example: car0 axle3 left
                first_on_bridge:
                  type: boolean
                  description: Whether that contact point was on the bridge then.
        timing:
          type: object
          additionalProperties: true
          properties:
            assembly_s: { type: number, description: 0 when the bridge was reused }
            eigen_s: { type: number, description: 0 when the bridge was reused }
            operators_s: { type: number, description: 'The factor and Z (direct), the modes and residual flexibility (modal); 0 when the bridge was reused.' }
            integration_s: { type: number }
            bridge:
              type: string
              enum: [built, reused]
              description: '`reused`: an earlier job on the same deck (same bridge fields and rail lines; for `direct` also the same dt, Newmark parameters and damping ratio) prepared it.'
    Series:
      type: object
      required: [name, unit, t, columns]
      properties:
        name: { type: string }
        unit: { type: string }
        t:
          type: array
          items: { type: number }
        columns:
          type: array
          items:
            type: object
            required: [label, values]
            properties:
              label: { type: string }
              probe: { $ref: '#/components/schemas/Probe' }
              values:
                type: array
                items: { type: number }
    Extremes:
      type: object
      required: [min, t_min, max, t_max]
      properties:
        min: { type: number }
        t_min: { type: number }
        max: { type: number }
        t_max: { type: number }
    Envelopes:
      type: object
      required: [probes, cars, contact]
      properties:
        probes:
          type: array
          items:
            type: object
            required: [probe, displacement, acceleration]
            properties:
              probe: { $ref: '#/components/schemas/Probe' }
              displacement: { $ref: '#/components/schemas/Extremes' }
              acceleration: { $ref: '#/components/schemas/Extremes' }
        cars:
          type: array
          items:
            type: object
            required: [car, max_abs_acceleration]
            properties:
              car: { type: integer }
              max_abs_acceleration: { type: number }
        contact:
          type: object
          description: The contact forces of the wheels on the bridge, as in the summary.
          required: [min_force, max_unloading_ratio]
          properties:
            min_force: { type: number }
            max_unloading_ratio: { type: number }
