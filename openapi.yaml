openapi: 3.0.3
info:
  title: tbis — train–bridge interaction simulation
  version: 1.0.0
  description: |
    Submit a job spec (a train crossing a beam or plate bridge), watch its
    progress, read its results. All quantities are SI except `speed_kmh`.
    Errors are `application/problem+json` (RFC 9457); a spec that fails
    validation carries an `errors` list of JSON Pointers into the submitted
    document. Human-readable contract: API.md.
servers:
  - url: http://127.0.0.1:8080
tags:
  - name: jobs
  - name: results
  - name: plots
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
        Unknown fields are an error.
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
  /v1/jobs/{id}/plots/envelope.svg:
    parameters:
      - $ref: '#/components/parameters/JobId'
    get:
      tags: [plots]
      operationId: plotEnvelope
      summary: Envelopes across the width at mid-span, as SVG
      description: |
        Two panels, displacement above acceleration: the maximum and the
        minimum over time of each probe on the fullest line across the
        width of span 0 (the mid-span line for the default probes),
        against the probe's `y`. Titled with the job's name (or id).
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
  /healthz:
    get:
      tags: [service]
      operationId: health
      summary: 200 when the store answers
      responses:
        '200':
          description: Healthy.
          content:
            application/json:
              schema:
                type: object
                required: [status]
                properties:
                  status: { type: string, enum: [ok] }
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
      description: Malformed JSON body or malformed path parameter.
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
    PayloadTooLarge:
      description: Body larger than the server's limit (8 MiB by default).
      content:
        application/problem+json:
          schema: { $ref: '#/components/schemas/Problem' }
    Unprocessable:
      description: |
        A well-formed spec that fails validation (with `errors`), a bad
        query parameter (an unknown plot column, a time window that is not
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
      required: [id, status, progress, created_at, started_at, finished_at, attempts, cancel_requested, error, spec]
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
          description: Claims so far (more than one after a restart interrupted a run; 3 interrupted runs fail the job).
        cancel_requested: { type: boolean }
        error: { $ref: '#/components/schemas/JobError' }
        spec:
          type: object
          description: The spec as run, every default filled in.
          additionalProperties: true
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
      description: The job document (API.md, "Job spec"). Everything but `bridge.model` has a default.
      required: [bridge]
      additionalProperties: false
      properties:
        name: { type: string }
        bridge:
          type: object
          required: [model]
          additionalProperties: false
          properties:
            model: { type: string, enum: [plate, beam] }
            spans: { type: integer, minimum: 1 }
            span_length: { type: number, description: m }
            width: { type: number, description: m }
            thickness: { type: number, description: m; or width_thickness_ratio }
            width_thickness_ratio: { type: number }
            youngs_modulus: { type: number, description: Pa }
            poisson_ratio: { type: number }
            density: { type: number, description: kg/m^3 }
            damping_ratio: { type: number }
            damping_model:
              type: string
              enum: [rayleigh, modal]
              default: rayleigh
              description: '`rayleigh`: `C = a M + b K` with `damping_ratio` at the two lowest modes (both solvers). `modal`: `damping_ratio` in every mode, as EN 1991-2 Table 6.6 prescribes; only with `analysis.solver: modal` (422 with `direct`, which has no such damping matrix).'
            plate:
              type: object
              additionalProperties: false
              properties:
                nodes_x: { type: integer }
                nodes_y: { type: integer }
                support_factor: { type: number }
                rbf_alpha: { type: number }
                rbf_q: { type: number }
                gauss_points: { type: integer }
                shear_integration:
                  type: string
                  enum: [full, reduced]
                  description: '`reduced`: the shear term with one Gauss point per background cell (bending keeps gauss_points), against shear locking of thin decks.'
            beam:
              type: object
              additionalProperties: false
              properties:
                elements_per_span: { type: integer }
        track:
          type: object
          additionalProperties: false
          properties:
            rail_y:
              type: array
              description: Lateral positions of the left and right contact lines, m.
              minItems: 2
              maxItems: 2
              items: { type: number }
        train:
          type: object
          description: '`kind: sprung` (default; `cars`, `car_length`, `speed_kmh`) or `kind: moving_forces` (`speed_kmh`, `axles`).'
          properties:
            kind: { type: string, enum: [sprung, moving_forces] }
            cars:
              description: A paper formation by count, or a list of cars.
              oneOf:
                - type: integer
                  minimum: 1
                - type: array
                  items:
                    type: object
                    additionalProperties: false
                    properties:
                      type: { type: string, enum: [motor, trailer] }
                      m_c: { type: number }
                      j_c: { type: number }
                      m_t: { type: number }
                      j_t: { type: number }
                      m_w: { type: number }
                      k_s: { type: number }
                      c_s: { type: number }
                      k_p: { type: number }
                      c_p: { type: number }
                      l_c: { type: number }
                      l_t: { type: number }
            car_length: { type: number }
            speed_kmh: { type: number }
            axles:
              type: array
              items:
                type: object
                required: [offset, force]
                additionalProperties: false
                properties:
                  offset: { type: number, description: m behind the first axle }
                  force: { type: number, description: 'N, downward' }
        irregularity:
          type: object
          description: >-
            `kind`: german (default), none, harmonic or profile, with that kind's fields.
            `german`: the German vertical spectrum S(O) = A_v O_c^2 / ((O^2 + O_r^2)(O^2 + O_c^2))
            (the published form, with the O_c^2 factor the paper's Eq. 61 omits), low A_v = 4.032e-7,
            high 1.080e-6, O_r = 0.0206, O_c = 0.8246 rad/m, by the trigonometric series over `bands`
            equal bands of [omega_min, omega_max]; phases from ChaCha20 (seed_from_u64(seed); stream 0
            for the left or both rails, 1 for an independent right rail), stable across releases.
            The profile of `length` m is centred on the bridge and must cover every wheel for the whole run.
            `harmonic`: amplitude cos(2 pi x / wavelength + phase). `profile`: samples at start + i spacing,
            natural cubic spline. `modulation` (Eq. 63): sqrt(c) on the bridge with half-sine transitions
            of `transition` m; default for german {c: 0.7, transition: 20}, none for the others.
          properties:
            kind: { type: string, enum: [german, none, harmonic, profile] }
            level: { type: string, enum: [low, high] }
            seed: { type: integer, minimum: 0 }
            length: { type: number }
            omega_min: { type: number }
            omega_max: { type: number }
            bands: { type: integer }
            rails: { type: string, enum: [identical, independent] }
            amplitude: { type: number }
            wavelength: { type: number }
            phase: { type: number }
            start: { type: number }
            spacing: { type: number }
            values:
              type: array
              items: { type: number }
            modulation:
              type: object
              nullable: true
              additionalProperties: false
              properties:
                c: { type: number }
                transition: { type: number }
        analysis:
          type: object
          additionalProperties: false
          properties:
            dx: { type: number, description: m per step; or dt }
            dt: { type: number, description: s }
            lead_in: { type: number }
            lead_out: { type: number }
            tail: { type: number }
            newmark_beta: { type: number }
            newmark_gamma: { type: number }
            solver:
              type: string
              enum: [direct, modal]
              default: direct
              description: '`direct`: every bridge DOF integrated, the span''s effective matrix factored once per run (the reference). `modal`: the lowest modes of a span (see `modal`), the modes above dropped (`results.modal.residual_flexibility` says whether their quasi-static flexibility was added; not yet in jobs); bridge accelerations come from the modes kept only (`results.modal.acceleration_band_hz`). Much faster, and its deck is reused across speeds; choose `direct` to check a modal result or when accelerations above the kept band matter.'
            modal:
              type: object
              additionalProperties: false
              description: Which modes `modal` keeps; at most one field. Neither keeps every mode up to 100 Hz.
              properties:
                max_frequency_hz: { type: number, exclusiveMinimum: 0, description: 'Every mode up to this frequency (at least the lowest).' }
                modes: { type: integer, minimum: 1, maximum: 500, description: The lowest this many modes. }
        outputs:
          type: object
          additionalProperties: false
          properties:
            probes:
              type: array
              items: { $ref: '#/components/schemas/Probe' }
            every: { type: integer, minimum: 1 }
    Probe:
      type: object
      required: [span, x, y]
      properties:
        span: { type: integer, minimum: 0 }
        x: { type: number }
        y: { type: number }
    ResultsIndex:
      type: object
      required: [steps, dt, every, frequencies_hz, rayleigh, series, summary, timing]
      properties:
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
            acceleration_band_hz: { type: number, description: 'Bridge accelerations cover [0, this] Hz: the highest mode kept.' }
            residual_flexibility: { type: boolean, description: 'Whether the quasi-static flexibility of the modes left out is in the displacements and the wheel–rail coupling.' }
        series:
          type: array
          items: { type: string }
        summary:
          type: object
          additionalProperties: true
          properties:
            min_bridge_displacement: { type: number }
            max_bridge_displacement: { type: number }
            max_abs_bridge_acceleration: { type: number }
            max_abs_carbody_acceleration: { type: number, nullable: true }
            min_contact_force: { type: number }
            max_contact_force: { type: number }
            max_unloading_ratio: { type: number }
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
          required: [min_force, max_unloading_ratio]
          properties:
            min_force: { type: number }
            max_unloading_ratio: { type: number }
