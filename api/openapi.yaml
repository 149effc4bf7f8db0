openapi: 3.1.0
info:
  title: ddrive
  version: 0.1.0
  summary: LQR tracking sessions for differential-drive robots, over REST and WebSocket.
  license:
    name: Proprietary, all rights reserved
    identifier: LicenseRef-Proprietary
  description: |
    One process runs many tracking sessions (a tracker, its config, a plant and its recorded
    frames) and serves them to the dashboard, scripts and supervisors.

    **Authentication.** Every route but `/healthz` and the static files needs the server's token
    as `Authorization: Bearer TOKEN` (else 401). WebSocket upgrades may give it as the `token`
    query parameter instead (browsers cannot set headers on upgrades). The dashboard is opened at
    `http://HOST:PORT/?token=TOKEN`, the URL the server prints when it starts.

    **Host and Origin.** The Host header must name the bind address (or `localhost` for a
    loopback bind) or a configured host name, else 421. A WebSocket upgrade whose Origin names
    another host gets 403. No CORS headers unless origins are configured.

    **Errors.** Every 4xx and 5xx body is `application/problem+json` (RFC 9457), see
    `components/schemas/Problem`; `pointer` names the offending field by JSON pointer into the
    request body (e.g. `/lqr/q`). Bad input changes nothing. Besides the responses each
    operation lists, any route may answer 405 (a method the path does not take; `Allow` lists
    those it does), 421 (Host), 431 (request headers above the limit) and 503 (the connection
    cap, the server shutting down, or out of memory). Every route but `/healthz` answers 429
    (with `Retry-After` [s]) beyond the per-client request rate (`--rate-limit`), and a request
    body above `--body-limit` gets 413 before any route sees it.

    **Units.** SI throughout: m, s, rad, m/s, rad/s; wheel commands in counts (-255..255).

    **Frames.** One object per control step, the same field names in REST, WebSocket and CSV
    (see `components/schemas/Frame`). Every frame carries its `step` index, so a client that sees
    a gap (a slow reader's queue drops the oldest frames) can fill it from
    `GET /api/v1/sessions/{id}/frames?from=A&to=B`.

    **Session states.** `created` → `running` ⇄ `paused` → `finished` | `stopped` | `faulted`;
    `reset` returns any state to `created` (frames cleared). Rates: `1`, `2`, `10` (times real
    time) or `"max"` (as fast as possible). A run that ends by itself gives its `stop_reason`:
    `duration`, `reached` or `fault`, with the fault's text in `fault` (the robot link dropped,
    its encoders went silent, a non-finite pose or command); a run stopped by request has none.

    **WebSocket streams.** Messages are JSON text frames, each an object with a `type`. The 101
    response of each stream route gives the schema of what the server sends, its request body
    what the client may send. A client message above 64 KiB closes the stream with code 1009;
    the server pings an idle stream; a reader whose queue stays full for 5 s is disconnected; on
    shutdown the server closes every stream with code 1001 (going away).
servers:
  - url: http://127.0.0.1:8080
security:
  - bearer: []
tags:
  - name: sessions
    description: Tracking sessions, their control, frames and streams.
  - name: simulation
    description: Stateless computations (batch runs, gains) and the reference libraries.
  - name: robots
    description: The robot bridge, calibration and the software stop.
  - name: storage
    description: Saved configurations and the recorded runs.
  - name: server
    description: Liveness, metrics and this document.
paths:
  /healthz:
    get:
      operationId: healthz
      tags: [server]
      summary: Liveness probe (no token needed, not rate limited).
      security: []
      responses:
        '200':
          description: The server is up.
          content:
            application/json:
              schema:
                type: object
                additionalProperties: false
                required: [status, sessions]
                properties:
                  status: {const: ok}
                  sessions: {type: integer, minimum: 0, description: sessions held}
        '421': {$ref: '#/components/responses/Misdirected'}
  /metrics:
    get:
      operationId: metrics
      tags: [server]
      summary: Prometheus text metrics.
      description: |
        `ddrive_sessions{state}`, `ddrive_steps_total`, `ddrive_steps_per_second`,
        `ddrive_fleet_clients`, `ddrive_estop_engaged`, `ddrive_websocket_clients`,
        `ddrive_frames_dropped_total`, `ddrive_http_connections`,
        `ddrive_http_connections_refused_total`, `ddrive_http_requests_total{route,code}`,
        `ddrive_http_request_duration_seconds{route}` (histogram), and
        `ddrive_http_route_info{route,method,path} 1` for every route of the server's table
        (`route` is the operationId here), `ddrive_robot_auth_refused_total{reason}` (robot
        connections refused for their credentials: `no_answer`, `no_key`, `wrong_answer`,
        `rate_limited`) and `ddrive_robot_connections_refused_total` (for an id already
        connected).
      responses:
        '200':
          description: Metrics in the Prometheus text exposition format 0.0.4.
          content:
            text/plain:
              schema: {type: string}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '429': {$ref: '#/components/responses/TooManyRequests'}
  /api/v1/openapi.yaml:
    get:
      operationId: openapi
      tags: [server]
      summary: This document.
      responses:
        '200':
          description: OpenAPI 3.1 description.
          content:
            application/yaml:
              schema: {type: string}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '429': {$ref: '#/components/responses/TooManyRequests'}
  /api/v1/sessions:
    get:
      operationId: sessions_list
      tags: [sessions]
      summary: Every session's summary.
      responses:
        '200':
          description: The sessions, oldest first.
          content:
            application/json:
              schema:
                type: object
                additionalProperties: false
                required: [sessions]
                properties:
                  sessions:
                    type: array
                    items: {$ref: '#/components/schemas/SessionSummary'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '429': {$ref: '#/components/responses/TooManyRequests'}
    post:
      operationId: sessions_create
      tags: [sessions]
      summary: Create a session from a config.
      description: |
        The body is a Config; absent fields take their defaults. The session starts in state
        `created` on the simulated plant. 429 (with `Retry-After`) when the server holds
        `--max-sessions` sessions already; 422 at `/duration` for a run longer than
        `--max-session-steps` steps.
      requestBody:
        required: true
        content:
          application/json:
            schema: {$ref: '#/components/schemas/Config'}
      responses:
        '201':
          description: Created; `Location` is `/api/v1/sessions/{id}`.
          headers:
            Location:
              description: The new session's URL path.
              required: true
              schema: {type: string}
          content:
            application/json:
              schema: {$ref: '#/components/schemas/Session'}
        '400': {$ref: '#/components/responses/BadRequest'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '413': {$ref: '#/components/responses/ContentTooLarge'}
        '422': {$ref: '#/components/responses/Unprocessable'}
        '429': {$ref: '#/components/responses/TooManyRequests'}
  /api/v1/sessions/{id}:
    parameters:
      - $ref: '#/components/parameters/SessionId'
    get:
      operationId: session_get
      tags: [sessions]
      summary: Config, state, latest frame and metrics.
      responses:
        '200':
          description: The session.
          content:
            application/json:
              schema: {$ref: '#/components/schemas/Session'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '404': {$ref: '#/components/responses/NotFound'}
        '429': {$ref: '#/components/responses/TooManyRequests'}
    patch:
      operationId: session_patch
      tags: [sessions]
      summary: Change the config (JSON merge patch, RFC 7396).
      description: |
        While `created`, any field. While `paused`, only `lqr`, `constraints` and `tolerance`
        (retuning mid-run; the new values apply from the next step, the recorded frames stay);
        another field gives 409 naming it. Other states: 409. The stream's clients get a
        `config` message.
      requestBody:
        required: true
        content:
          application/merge-patch+json:
            schema: {$ref: '#/components/schemas/ConfigPatch'}
          application/json:
            schema: {$ref: '#/components/schemas/ConfigPatch'}
      responses:
        '200':
          description: The session with its new config.
          content:
            application/json:
              schema: {$ref: '#/components/schemas/Session'}
        '400': {$ref: '#/components/responses/BadRequest'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '404': {$ref: '#/components/responses/NotFound'}
        '409': {$ref: '#/components/responses/Conflict'}
        '413': {$ref: '#/components/responses/ContentTooLarge'}
        '422': {$ref: '#/components/responses/Unprocessable'}
        '429': {$ref: '#/components/responses/TooManyRequests'}
    delete:
      operationId: session_delete
      tags: [sessions]
      summary: Stop and delete the session; its streams get a `deleted` message and close.
      responses:
        '204': {description: Deleted.}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '404': {$ref: '#/components/responses/NotFound'}
        '429': {$ref: '#/components/responses/TooManyRequests'}
  /api/v1/sessions/{id}/start:
    parameters:
      - $ref: '#/components/parameters/SessionId'
    post:
      operationId: session_start
      tags: [sessions]
      summary: Start (from created) or resume (from paused), at a rate.
      description: |
        409 once the run has ended (reset it first) and while the software stop is engaged.
        A session bound to a robot runs in real time: another rate gives 422 at `/rate`.
      requestBody:
        required: false
        content:
          application/json:
            schema:
              type: object
              additionalProperties: false
              properties:
                rate: {$ref: '#/components/schemas/Rate'}
      responses:
        '200':
          description: The session summary after the change.
          content:
            application/json:
              schema: {$ref: '#/components/schemas/SessionSummary'}
        '400': {$ref: '#/components/responses/BadRequest'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '404': {$ref: '#/components/responses/NotFound'}
        '409': {$ref: '#/components/responses/Conflict'}
        '413': {$ref: '#/components/responses/ContentTooLarge'}
        '422': {$ref: '#/components/responses/Unprocessable'}
        '429': {$ref: '#/components/responses/TooManyRequests'}
  /api/v1/sessions/{id}/pause:
    parameters:
      - $ref: '#/components/parameters/SessionId'
    post:
      operationId: session_pause
      tags: [sessions]
      summary: Pause a running session (a robot gets 0 0 and stands still).
      responses:
        '200':
          description: The session summary after the change.
          content:
            application/json:
              schema: {$ref: '#/components/schemas/SessionSummary'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '404': {$ref: '#/components/responses/NotFound'}
        '409': {$ref: '#/components/responses/Conflict'}
        '429': {$ref: '#/components/responses/TooManyRequests'}
  /api/v1/sessions/{id}/stop:
    parameters:
      - $ref: '#/components/parameters/SessionId'
    post:
      operationId: session_stop
      tags: [sessions]
      summary: Stop a created, running or paused session for good (state `stopped`).
      responses:
        '200':
          description: The session summary after the change.
          content:
            application/json:
              schema: {$ref: '#/components/schemas/SessionSummary'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '404': {$ref: '#/components/responses/NotFound'}
        '409': {$ref: '#/components/responses/Conflict'}
        '429': {$ref: '#/components/responses/TooManyRequests'}
  /api/v1/sessions/{id}/reset:
    parameters:
      - $ref: '#/components/parameters/SessionId'
    post:
      operationId: session_reset
      tags: [sessions]
      summary: Back to `created` with no frames, from any state.
      responses:
        '200':
          description: The session summary after the change.
          content:
            application/json:
              schema: {$ref: '#/components/schemas/SessionSummary'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '404': {$ref: '#/components/responses/NotFound'}
        '429': {$ref: '#/components/responses/TooManyRequests'}
  /api/v1/sessions/{id}/bind:
    parameters:
      - $ref: '#/components/parameters/SessionId'
    post:
      operationId: session_bind
      tags: [sessions]
      summary: Bind the session to a robot (or back to the simulated plant with null).
      description: |
        Only while `created` (409 otherwise). An unknown robot gives 422 at `/robot`; a robot
        that is not connected, already driven, or held by the software stop gives 409. Binding
        takes the robot's calibrated motor map into the config, and, when the robot has an
        identification and the config no `control.model`, the identified lag and dead time as
        `control.model` (`"model": "robot"`, resolved to its numbers).
      requestBody:
        required: true
        content:
          application/json:
            schema:
              type: object
              additionalProperties: false
              required: [robot]
              properties:
                robot: {type: [string, 'null'], description: 'a robot id, or null for the simulator'}
      responses:
        '200':
          description: The session summary after the change.
          content:
            application/json:
              schema: {$ref: '#/components/schemas/SessionSummary'}
        '400': {$ref: '#/components/responses/BadRequest'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '404': {$ref: '#/components/responses/NotFound'}
        '409': {$ref: '#/components/responses/Conflict'}
        '413': {$ref: '#/components/responses/ContentTooLarge'}
        '422': {$ref: '#/components/responses/Unprocessable'}
        '429': {$ref: '#/components/responses/TooManyRequests'}
  /api/v1/sessions/{id}/frames:
    parameters:
      - $ref: '#/components/parameters/SessionId'
      - name: from
        in: query
        description: First step, inclusive (default 0).
        schema: {type: integer, minimum: 0}
      - name: to
        in: query
        description: Last step, exclusive (default all).
        schema: {type: integer, minimum: 0}
      - name: format
        in: query
        description: '`csv` as an alternative to `Accept: text/csv`.'
        schema: {enum: [json, csv]}
    get:
      operationId: session_frames
      tags: [sessions]
      summary: 'Recorded frames as JSON, or CSV for `Accept: text/csv`.'
      description: |
        The session keeps its last `--history-window` seconds of run time (10 minutes by default)
        in memory; older frames come from the run's record. The body is streamed (chunked), so
        a day-long run's export is never one string in memory. Frames missing from an
        incomplete record are missing here too. A query parameter that does not parse gives 422.
      responses:
        '200':
          description: The frames with from <= step < to.
          content:
            application/json:
              schema:
                type: object
                additionalProperties: false
                required: [id, frames]
                properties:
                  id: {type: string, description: the session's id}
                  frames:
                    type: array
                    items: {$ref: '#/components/schemas/Frame'}
            text/csv:
              schema:
                type: string
                description: |
                  A header line with the frame's field names (the gain as columns k11 k12 k13
                  k21 k22 k23; x_true, y_true, theta_true last on the realistic plant), then one
                  line per frame.
        '401': {$ref: '#/components/responses/Unauthorized'}
        '404': {$ref: '#/components/responses/NotFound'}
        '422': {$ref: '#/components/responses/Unprocessable'}
        '429': {$ref: '#/components/responses/TooManyRequests'}
  /api/v1/sessions/{id}/mcap:
    parameters:
      - $ref: '#/components/parameters/SessionId'
    get:
      operationId: session_mcap
      tags: [sessions]
      summary: The run so far as an MCAP file, for Foxglove and the MCAP tools.
      description: |
        Every frame recorded so far (a running session's too; those older than the
        `--history-window` read from the run's record), streamed (chunked), as MCAP (mcap.dev): zstd
        chunks with message indexes, chunk indexes, statistics and a summary. JSON messages
        with `jsonschema` schemas on /ddrive/pose and /ddrive/reference (foxglove.PoseInFrame),
        /ddrive/pose_true (the realistic plant's true pose), /ddrive/frame (the Frame),
        /ddrive/scene (foxglove.SceneUpdate: the reference curve, or the waypoints with their
        tolerance) and /ddrive/log (foxglove.Log: the run's events and faults); log times are
        the run's time t. The config is the metadata record `ddrive.config`.
      responses:
        '200':
          description: The MCAP file (Content-Disposition names it session-ID.mcap).
          content:
            application/octet-stream:
              schema: {type: string, description: 'MCAP bytes: magic 0x89 "MCAP0" CR LF first and last.'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '404': {$ref: '#/components/responses/NotFound'}
        '429': {$ref: '#/components/responses/TooManyRequests'}
  /api/v1/sessions/{id}/stream:
    parameters:
      - $ref: '#/components/parameters/SessionId'
      - $ref: '#/components/parameters/token'
    get:
      operationId: session_stream
      tags: [sessions]
      summary: WebSocket stream of one session.
      description: |
        First a `hello` with the session, its config and every frame recorded so far (a late
        joiner can draw the whole run); a hello may come again after a reset and replaces
        everything the client holds. Then a `frame` per control step in step order, a `state`
        on every state change (with the metrics once the run has ended), a `config` after a
        PATCH, and `deleted` before the server closes the stream of a deleted session. A client
        message the server refuses gets an `error` (a problem's fields). A plain GET without
        an upgrade gets 426.
      requestBody:
        required: false
        description: Not an HTTP body. Once upgraded, each WebSocket message the client may send.
        content:
          application/json:
            schema: {$ref: '#/components/schemas/StreamCommand'}
      responses:
        '101':
          description: |
            Switching protocols. Not an HTTP body: from then on each WebSocket text message
            the server sends is one of these.
          content:
            application/json:
              schema: {$ref: '#/components/schemas/SessionStreamMessage'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '403': {$ref: '#/components/responses/Forbidden'}
        '404': {$ref: '#/components/responses/NotFound'}
        '426': {$ref: '#/components/responses/UpgradeRequired'}
        '429': {$ref: '#/components/responses/TooManyRequests'}
  /api/v1/stream:
    parameters:
      - $ref: '#/components/parameters/token'
      - name: view
        in: query
        description: |
          The form of the periodic summary: `full` (the default), a `fleet` message of every
          session's summary with its latest frame; or `map`, a `fleet_map` message of what a
          map of the fleet, its alerts and its table show, one array per field, with the
          figures rounded (about an eighth of the bytes). Any other value gives 422 before the
          upgrade. The events are the same in both.
        schema: {enum: [full, map], default: full}
    get:
      operationId: fleet_stream
      tags: [sessions]
      summary: WebSocket fleet stream.
      description: |
        A `fleet` summary (or with `view=map` a `fleet_map` one) on connect and then at 5 Hz;
        every session's `state` changes, `created` and `deleted`; `estop` when the software
        stop latch changes; and `event`s: robots connecting and disconnecting, calibration
        progress (about twice a second and when a job ends), a serial device that cannot be
        opened. The server ignores what a fleet client sends. A plain GET without an upgrade
        gets 426.
      responses:
        '101':
          description: |
            Switching protocols. Not an HTTP body: from then on each WebSocket text message
            the server sends is one of these.
          content:
            application/json:
              schema: {$ref: '#/components/schemas/FleetStreamMessage'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '403': {$ref: '#/components/responses/Forbidden'}
        '422': {$ref: '#/components/responses/Unprocessable'}
        '426': {$ref: '#/components/responses/UpgradeRequired'}
        '429': {$ref: '#/components/responses/TooManyRequests'}
  /api/v1/simulate:
    post:
      operationId: simulate
      tags: [simulation]
      summary: Stateless batch run of a config.
      description: |
        Returns every frame, the run's metrics (the summary fields of `ddrive-sim`) and the
        reference's feasibility against the motor map's limits.
        `?frames=false` returns the metrics only (`frames` is then empty). Runs with more
        steps than the server's batch limit (duration / dt, `--max-batch-steps`) give 422 at
        `/duration`.
      parameters:
        - name: frames
          in: query
          description: '`false` or `0`: no frames, only the metrics.'
          schema: {type: boolean, default: true}
      requestBody:
        required: true
        content:
          application/json:
            schema: {$ref: '#/components/schemas/Config'}
      responses:
        '200':
          description: Frames and metrics.
          content:
            application/json:
              schema:
                type: object
                additionalProperties: false
                required: [frames, metrics, feasibility]
                properties:
                  frames:
                    type: array
                    items: {$ref: '#/components/schemas/Frame'}
                  metrics: {$ref: '#/components/schemas/Metrics'}
                  feasibility: {$ref: '#/components/schemas/Feasibility'}
        '400': {$ref: '#/components/responses/BadRequest'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '413': {$ref: '#/components/responses/ContentTooLarge'}
        '422': {$ref: '#/components/responses/Unprocessable'}
        '429': {$ref: '#/components/responses/TooManyRequests'}
  /api/v1/feasibility:
    post:
      operationId: feasibility
      tags: [simulation]
      summary: Whether the robot can follow a config's reference, before a run.
      description: |
        The wheel speeds the reference itself asks for at each step, omega_R = (V_d + R omega_d) / r
        and omega_L = (V_d - R omega_d) / r, against the motor map's omega_255 per wheel and
        direction (a bound session's robot calibration is its motor map). A path asks for its
        speed, a point for point_speed.
      requestBody:
        required: true
        content:
          application/json:
            schema: {$ref: '#/components/schemas/Config'}
      responses:
        '200':
          description: The reference's demands against the limits.
          content:
            application/json:
              schema: {$ref: '#/components/schemas/Feasibility'}
        '400': {$ref: '#/components/responses/BadRequest'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '413': {$ref: '#/components/responses/ContentTooLarge'}
        '422': {$ref: '#/components/responses/Unprocessable'}
        '429': {$ref: '#/components/responses/TooManyRequests'}
  /api/v1/gain:
    post:
      operationId: gain
      tags: [simulation]
      summary: LQR gain, Riccati solution and closed-loop eigenvalues at one reference.
      requestBody:
        required: true
        content:
          application/json:
            schema:
              type: object
              additionalProperties: false
              required: [v]
              properties:
                v:
                  type: number
                  minimum: -100
                  maximum: 100
                  description: V_d [m/s], may be negative
                theta:
                  type: number
                  default: 0
                  minimum: -3.141592653589793
                  maximum: 3.141592653589793
                  description: theta_d [rad]
                dt:
                  type: number
                  default: 0.05
                  minimum: 0.001
                  maximum: 1
                  description: Ts [s]
                q: {$ref: '#/components/schemas/StateWeight'}
                r: {$ref: '#/components/schemas/InputWeight'}
      responses:
        '200':
          description: The solution.
          content:
            application/json:
              schema:
                type: object
                additionalProperties: false
                required: [K, P, eigenvalues, spectral_radius, converged, iterations, residual]
                properties:
                  K: {$ref: '#/components/schemas/Gain'}
                  P:
                    description: The DARE's solution, 3x3 as its rows (symmetric).
                    type: array
                    minItems: 3
                    maxItems: 3
                    items: {type: array, minItems: 3, maxItems: 3, items: {type: number}}
                  eigenvalues:
                    description: The three eigenvalues of A - B K, as [re, im] pairs.
                    type: array
                    minItems: 3
                    maxItems: 3
                    items: {type: array, minItems: 2, maxItems: 2, items: {type: number}}
                  spectral_radius:
                    type: number
                    minimum: 0
                    description: the largest |eigenvalue| of A - B K (below 1 is stable)
                  converged: {type: boolean, description: whether the DARE solver converged}
                  iterations: {type: integer, minimum: 0, description: doubling steps taken}
                  residual:
                    type: number
                    minimum: 0
                    description: the DARE's residual norm at the solution
        '400': {$ref: '#/components/responses/BadRequest'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '413': {$ref: '#/components/responses/ContentTooLarge'}
        '422': {$ref: '#/components/responses/Unprocessable'}
        '429': {$ref: '#/components/responses/TooManyRequests'}
  /api/v1/compare:
    post:
      operationId: compare
      tags: [simulation]
      summary: Run a scorecard suite and answer its table.
      description: |
        Every scenario x variant x seed of the suite runs on the simulated plant (a variant's
        patch merged into the scenario's config by RFC 7396, a seed set at `/plant/seed` of a
        realistic scenario), on the server's worker thread, off the I/O threads. A bad suite
        gives 422 naming the field inside the suite (`/variants/1/patch/lqr/q`); more than 64
        scenarios, 24 variants, 16 seeds or 10^6 control steps in all give 413 naming the
        limit. For a progress bar, use `/api/v1/compare/jobs`.
      requestBody:
        required: true
        content:
          application/json:
            schema: {$ref: '#/components/schemas/Suite'}
      responses:
        '200':
          description: One row per run, one summary per variant, and the best variant per figure.
          content:
            application/json:
              schema: {$ref: '#/components/schemas/Scorecard'}
        '400': {$ref: '#/components/responses/BadRequest'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '413': {$ref: '#/components/responses/ContentTooLarge'}
        '422': {$ref: '#/components/responses/Unprocessable'}
        '429': {$ref: '#/components/responses/TooManyRequests'}
  /api/v1/compare/jobs:
    post:
      operationId: compare_job_create
      tags: [simulation]
      summary: Start a scorecard suite in the background.
      description: |
        The suite is checked first (400, 413 and 422 as for `/api/v1/compare`); at most two
        run at once (429). The newest 16 jobs are kept.
      requestBody:
        required: true
        content:
          application/json:
            schema: {$ref: '#/components/schemas/Suite'}
      responses:
        '202':
          description: Started; poll the job at its Location.
          headers:
            Location:
              description: '`/api/v1/compare/jobs/{id}`'
              required: true
              schema: {type: string}
          content:
            application/json:
              schema: {$ref: '#/components/schemas/CompareJob'}
        '400': {$ref: '#/components/responses/BadRequest'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '413': {$ref: '#/components/responses/ContentTooLarge'}
        '422': {$ref: '#/components/responses/Unprocessable'}
        '429': {$ref: '#/components/responses/TooManyRequests'}
  /api/v1/compare/jobs/{id}:
    parameters:
      - $ref: '#/components/parameters/CompareJobId'
    get:
      operationId: compare_job_get
      tags: [simulation]
      summary: A scorecard job's progress, and its result once done.
      responses:
        '200':
          description: The job.
          content:
            application/json:
              schema: {$ref: '#/components/schemas/CompareJob'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '404': {$ref: '#/components/responses/NotFound'}
        '429': {$ref: '#/components/responses/TooManyRequests'}
    delete:
      operationId: compare_job_delete
      tags: [simulation]
      summary: Cancel a scorecard job (before its next run) and forget it.
      responses:
        '204': {description: Cancelled.}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '404': {$ref: '#/components/responses/NotFound'}
        '429': {$ref: '#/components/responses/TooManyRequests'}
  /api/v1/tune/jobs:
    post:
      operationId: tune_job_create
      tags: [simulation]
      summary: Tune a variant's parameters on a scorecard suite, in the background.
      description: |
        Searches the parameters (JSON pointers into the config, each with a range and a linear
        or log scale) for the lowest objective (a weighted sum of the scorecard's summary
        figures) under its constraints: NLopt's CRS2 (or ESCH, DIRECT-L, random points), then
        a BOBYQA (or COBYLA) polish, deterministic per seed. Every member but `suite` is
        optional; the defaults are the diagonals of `lqr.q` (x and y tied, 0.1-100) and
        `lqr.r` (0.1-10), `lqr.integral.q` (0.1-30) when the base integrates, all log, and
        the time-scaling margin (0.6-0.95) when the base scales time; the objective
        `mean_error_after_2s + path_deviation_rms` with saturation <= 2 % and smoothness and
        time to finish <= 1.5x the base's; 300 evaluations or 120 s. The document is checked
        first (400, 413 with the suite limits of `/api/v1/compare` or a budget above 5000
        evaluations or 900 s, 422 naming the member by pointer); one tune runs at a time
        (429). The newest 8 jobs are kept.
      requestBody:
        required: true
        content:
          application/json:
            schema: {$ref: '#/components/schemas/Tune'}
      responses:
        '202':
          description: Started; poll the job at its Location.
          headers:
            Location:
              description: '`/api/v1/tune/jobs/{id}`'
              required: true
              schema: {type: string}
          content:
            application/json:
              schema: {$ref: '#/components/schemas/TuneJob'}
        '400': {$ref: '#/components/responses/BadRequest'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '413': {$ref: '#/components/responses/ContentTooLarge'}
        '422': {$ref: '#/components/responses/Unprocessable'}
        '429': {$ref: '#/components/responses/TooManyRequests'}
  /api/v1/tune/jobs/{id}:
    parameters:
      - $ref: '#/components/parameters/TuneJobId'
    get:
      operationId: tune_job_get
      tags: [simulation]
      summary: A tune's progress (the trace so far), and its answer once done.
      parameters:
        - name: since
          in: query
          required: false
          description: Only the trace entries after the first `since` (for a live plot).
          schema: {type: integer, minimum: 0}
      responses:
        '200':
          description: The job.
          content:
            application/json:
              schema: {$ref: '#/components/schemas/TuneJob'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '404': {$ref: '#/components/responses/NotFound'}
        '429': {$ref: '#/components/responses/TooManyRequests'}
    delete:
      operationId: tune_job_delete
      tags: [simulation]
      summary: Cancel a tune (before its next evaluation) and forget it.
      responses:
        '204': {description: Cancelled.}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '404': {$ref: '#/components/responses/NotFound'}
        '429': {$ref: '#/components/responses/TooManyRequests'}
  /api/v1/suites/standard:
    get:
      operationId: suite_standard
      tags: [simulation]
      summary: The standard scorecard suite.
      description: |
        The report's six scenarios on the ideal and the constrained plant, the lab robot as it
        really is on the figure-8, the sine path and the forward-backward curve, a straight
        line with a motor gain error; the report's LQR as its variant; seeds 1, 2, 3.
        `ddrive-sim compare` runs it when given no suite.
      responses:
        '200':
          description: The suite.
          content:
            application/json:
              schema: {$ref: '#/components/schemas/Suite'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '429': {$ref: '#/components/responses/TooManyRequests'}
  /api/v1/scorecard/figures:
    get:
      operationId: scorecard_figures
      tags: [simulation]
      summary: The figures a scorecard compares, as every table of it shows them.
      description: |
        One entry per figure, in the order the tables show them: its key in the rows, the
        summary and `best`, its label, the unit it is shown in (the value times
        `display_scale`, to `decimals`), which way is better, and whether each row carries it.
      responses:
        '200':
          description: The figures.
          content:
            application/json:
              schema: {$ref: '#/components/schemas/ScorecardFigures'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '429': {$ref: '#/components/responses/TooManyRequests'}
  /api/v1/scorecard/run-config:
    post:
      operationId: scorecard_run_config
      tags: [simulation]
      summary: The config one run of a suite is made with.
      description: |
        The scenario's config with the variant's patch merged in as the scorecard merges it
        (RFC 7396, a patch's motor slope or deadband replacing the per-wheel ones it covers),
        the seed at `/plant/seed` of a plant that draws at random and a robot's plant
        resolved: what `/api/v1/simulate` runs again to open a scorecard row. The suite is
        checked whole (its errors named inside it, `/suite/variants/1/patch/lqr/q`); an unknown
        scenario or variant name, or a seed not in the suite's `seeds`, gives 422 at
        `/scenario`, `/variant` or `/seed`. Absent, the seed is the suite's first.
      requestBody:
        required: true
        content:
          application/json:
            schema:
              type: object
              additionalProperties: false
              required: [suite, scenario, variant]
              properties:
                suite: {$ref: '#/components/schemas/Suite'}
                scenario: {type: string, description: a scenario's name in the suite}
                variant: {type: string, description: a variant's name in the suite}
                seed: {type: integer, minimum: 0, description: one of the suite's seeds}
      responses:
        '200':
          description: The run's config, every field present.
          content:
            application/json:
              schema:
                type: object
                additionalProperties: false
                required: [config]
                properties:
                  config: {$ref: '#/components/schemas/Config'}
        '400': {$ref: '#/components/responses/BadRequest'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '413': {$ref: '#/components/responses/ContentTooLarge'}
        '422': {$ref: '#/components/responses/Unprocessable'}
        '429': {$ref: '#/components/responses/TooManyRequests'}
  /api/v1/config/merge:
    post:
      operationId: config_merge
      tags: [simulation]
      summary: A config with a merge patch merged in, as the scorecard merges a variant.
      description: |
        `patch` merged into `config` as the scorecard merges a variant's patch into a
        scenario's config: RFC 7396 (a member set to null removes it, an array or any other
        value replaces the config's), a patch's motor slope or deadband replacing the
        per-wheel ones it covers (`{"constraints": {"motor": {"slope": 11}}}` sets every
        wheel's, forward and reverse), and a patch's `plant` naming a `robot` replacing the
        config's plant block. The config's fields the patch does not touch stay as written: a
        robot's name for its plant (`"plant": {"robot": ID}`) is kept, not resolved. The
        result is checked as `POST /api/v1/sessions` checks a config; a refusal names the
        field in the part it came from (`/patch/lqr/q`, `/config/dt`). The dashboard applies
        a tuned variant to its form with it.
      requestBody:
        required: true
        content:
          application/json:
            schema:
              type: object
              additionalProperties: false
              required: [config, patch]
              properties:
                config: {$ref: '#/components/schemas/Config'}
                patch: {$ref: '#/components/schemas/ConfigPatch'}
      responses:
        '200':
          description: The merged config, its fields as written (absent ones stay absent).
          content:
            application/json:
              schema:
                type: object
                additionalProperties: false
                required: [config]
                properties:
                  config: {$ref: '#/components/schemas/Config'}
        '400': {$ref: '#/components/responses/BadRequest'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '413': {$ref: '#/components/responses/ContentTooLarge'}
        '422': {$ref: '#/components/responses/Unprocessable'}
        '429': {$ref: '#/components/responses/TooManyRequests'}
  /api/v1/curves:
    get:
      operationId: curves
      tags: [simulation]
      summary: The curve library for trajectory references.
      responses:
        '200':
          description: Curves in display order.
          content:
            application/json:
              schema:
                type: object
                additionalProperties: false
                required: [curves]
                properties:
                  curves:
                    type: array
                    items:
                      type: object
                      additionalProperties: false
                      required: [name, description]
                      properties:
                        name: {$ref: '#/components/schemas/CurveName'}
                        description: {type: string}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '429': {$ref: '#/components/responses/TooManyRequests'}
  /api/v1/presets:
    get:
      operationId: presets
      tags: [simulation]
      summary: The report's scenarios as ready-to-load configs.
      responses:
        '200':
          description: Presets.
          content:
            application/json:
              schema:
                type: object
                additionalProperties: false
                required: [presets]
                properties:
                  presets:
                    type: array
                    items:
                      type: object
                      additionalProperties: false
                      required: [name, title, description, config]
                      properties:
                        name: {type: string}
                        title: {type: string}
                        description: {type: string}
                        config: {$ref: '#/components/schemas/EffectiveConfig'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '429': {$ref: '#/components/responses/TooManyRequests'}
  /api/v1/estop:
    get:
      operationId: estop_get
      tags: [robots]
      summary: The software stop latch.
      responses:
        '200':
          description: Latch state.
          content:
            application/json:
              schema:
                type: object
                additionalProperties: false
                required: [engaged]
                properties:
                  engaged: {type: boolean}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '429': {$ref: '#/components/responses/TooManyRequests'}
    post:
      operationId: estop_set
      tags: [robots]
      summary: Engage (stops every running or paused session; starts give 409) or release.
      description: |
        A software stop, not an emergency stop. Engaging also sends 0 0 to every robot and ends
        every calibration; while engaged, sessions and calibrations do not start. Releasing it
        starts nothing.
      requestBody:
        required: true
        content:
          application/json:
            schema:
              type: object
              additionalProperties: false
              required: [engaged]
              properties:
                engaged: {type: boolean}
      responses:
        '200':
          description: Latch state after the change.
          content:
            application/json:
              schema:
                type: object
                additionalProperties: false
                required: [engaged, stopped]
                properties:
                  engaged: {type: boolean}
                  stopped: {type: integer, minimum: 0, description: sessions stopped by this call}
        '400': {$ref: '#/components/responses/BadRequest'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '413': {$ref: '#/components/responses/ContentTooLarge'}
        '422': {$ref: '#/components/responses/Unprocessable'}
        '429': {$ref: '#/components/responses/TooManyRequests'}
  /api/v1/robots:
    get:
      operationId: robots_list
      tags: [robots]
      summary: Every robot the bridge knows, connected or not (restored from the data directory).
      responses:
        '200':
          description: The fleet.
          content:
            application/json:
              schema:
                type: object
                additionalProperties: false
                required: [robots, estop, refused, auth]
                properties:
                  robots: {type: array, items: {$ref: '#/components/schemas/Robot'}}
                  estop: {type: boolean, description: the software stop latch}
                  refused:
                    type: integer
                    minimum: 0
                    description: connections refused for a duplicate id
                  auth: {$ref: '#/components/schemas/RobotAuthPolicy'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '429': {$ref: '#/components/responses/TooManyRequests'}
  /api/v1/robots/{id}:
    parameters:
      - $ref: '#/components/parameters/RobotId'
    get:
      operationId: robot_get
      tags: [robots]
      summary: One robot.
      responses:
        '200':
          description: The robot.
          content:
            application/json:
              schema: {$ref: '#/components/schemas/Robot'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '404': {$ref: '#/components/responses/NotFound'}
        '429': {$ref: '#/components/responses/TooManyRequests'}
    delete:
      operationId: robot_delete
      tags: [robots]
      summary: Forget a robot that is neither connected nor driven, with its calibrations.
      responses:
        '204': {description: Forgotten.}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '404': {$ref: '#/components/responses/NotFound'}
        '409': {$ref: '#/components/responses/Conflict'}
        '429': {$ref: '#/components/responses/TooManyRequests'}
  /api/v1/robots/{id}/calibration:
    parameters:
      - $ref: '#/components/parameters/RobotId'
    post:
      operationId: robot_calibrate
      tags: [robots]
      summary: Start a calibration job (bisection for L, a least-squares fit of the slope).
      description: |
        The robot must be connected and not driven (409 otherwise, and while the software stop
        is engaged). Both wheels turn forwards then backwards for about half a minute with the
        default options. The result is stored before the job reports done, and used by the
        robot's sessions from then on; a failed job leaves the previous calibration in place.
      requestBody:
        required: false
        content:
          application/json:
            schema: {$ref: '#/components/schemas/CalibrationOptions'}
      responses:
        '202':
          description: Started; `Location` names the job.
          headers:
            Location:
              description: '`/api/v1/robots/{id}/calibration/job`'
              required: true
              schema: {type: string}
          content:
            application/json:
              schema: {$ref: '#/components/schemas/CalibrationJob'}
        '400': {$ref: '#/components/responses/BadRequest'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '404': {$ref: '#/components/responses/NotFound'}
        '409': {$ref: '#/components/responses/Conflict'}
        '413': {$ref: '#/components/responses/ContentTooLarge'}
        '422': {$ref: '#/components/responses/Unprocessable'}
        '429': {$ref: '#/components/responses/TooManyRequests'}
    get:
      operationId: robot_calibration_get
      tags: [robots]
      summary: The calibration in use (404 while the robot has none).
      responses:
        '200':
          description: Per wheel and direction.
          content:
            application/json:
              schema: {$ref: '#/components/schemas/RobotCalibration'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '404': {$ref: '#/components/responses/NotFound'}
        '429': {$ref: '#/components/responses/TooManyRequests'}
    put:
      operationId: robot_calibration_put
      tags: [robots]
      summary: Set a calibration by hand (stored with synchronous=FULL before the 200).
      description: 409 while a calibration job runs on the robot.
      requestBody:
        required: true
        content:
          application/json:
            schema: {$ref: '#/components/schemas/CalibrationInput'}
      responses:
        '200':
          description: Stored and in use.
          content:
            application/json:
              schema: {$ref: '#/components/schemas/RobotCalibration'}
        '400': {$ref: '#/components/responses/BadRequest'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '404': {$ref: '#/components/responses/NotFound'}
        '409': {$ref: '#/components/responses/Conflict'}
        '413': {$ref: '#/components/responses/ContentTooLarge'}
        '422': {$ref: '#/components/responses/Unprocessable'}
        '429': {$ref: '#/components/responses/TooManyRequests'}
  /api/v1/robots/{id}/calibration/job:
    parameters:
      - $ref: '#/components/parameters/RobotId'
    get:
      operationId: robot_calibration_job
      tags: [robots]
      summary: The progress of the robot's calibration job, or how it ended.
      description: 404 when no calibration has run on the robot since the server started.
      responses:
        '200':
          description: The job.
          content:
            application/json:
              schema: {$ref: '#/components/schemas/CalibrationJob'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '404': {$ref: '#/components/responses/NotFound'}
        '429': {$ref: '#/components/responses/TooManyRequests'}
    delete:
      operationId: robot_calibration_abort
      tags: [robots]
      summary: Abort the job (the robot gets 0 0; the previous calibration stays).
      responses:
        '200':
          description: The job after the abort.
          content:
            application/json:
              schema: {$ref: '#/components/schemas/CalibrationJob'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '404': {$ref: '#/components/responses/NotFound'}
        '429': {$ref: '#/components/responses/TooManyRequests'}
  /api/v1/robots/{id}/calibrations:
    parameters:
      - $ref: '#/components/parameters/RobotId'
    get:
      operationId: robot_calibrations
      tags: [robots]
      summary: The robot's calibration history, newest first.
      responses:
        '200':
          description: The history.
          content:
            application/json:
              schema:
                type: object
                additionalProperties: false
                required: [calibrations]
                properties:
                  calibrations:
                    type: array
                    items: {$ref: '#/components/schemas/StoredCalibration'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '404': {$ref: '#/components/responses/NotFound'}
        '429': {$ref: '#/components/responses/TooManyRequests'}
  /api/v1/robots/{id}/identification:
    parameters:
      - $ref: '#/components/parameters/RobotId'
    post:
      operationId: robot_identify
      tags: [robots]
      summary: Start an identification job (the wheels' motor map, time constants and the dead time).
      description: |
        The robot must be connected and not driven (409 otherwise: a session drives it, a
        calibration or an identification runs, or the software stop is engaged). Both wheels
        follow an excitation for `duration` seconds, straight and turning in place, forward and
        reverse, each motion followed by its mirror so that the robot stays near its start; the
        job records every CMD and every ENC and POSE line with the robot's timestamps, then fits
        per wheel and direction the slope and deadband, per wheel the time constant and for the
        robot the dead time. A result whose data suffice is stored (synchronous=FULL) before the
        job reports done and is the robot's identification from then on; one whose data do not
        suffice fails the job with the fit's messages and is stored as nothing. A disconnect,
        an abort or the software stop fails the job, and the previous identification stays.
      requestBody:
        required: false
        content:
          application/json:
            schema: {$ref: '#/components/schemas/IdentificationOptions'}
      responses:
        '202':
          description: Started; `Location` names the job.
          headers:
            Location:
              description: '`/api/v1/robots/{id}/identification/job`'
              required: true
              schema: {type: string}
          content:
            application/json:
              schema: {$ref: '#/components/schemas/IdentificationJob'}
        '400': {$ref: '#/components/responses/BadRequest'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '404': {$ref: '#/components/responses/NotFound'}
        '409': {$ref: '#/components/responses/Conflict'}
        '413': {$ref: '#/components/responses/ContentTooLarge'}
        '422': {$ref: '#/components/responses/Unprocessable'}
        '429': {$ref: '#/components/responses/TooManyRequests'}
    get:
      operationId: robot_identification_get
      tags: [robots]
      summary: The identification in use (404 while the robot has none).
      description: '`"plant": {"robot": ID}` in any config resolves to its `plant` block.'
      responses:
        '200':
          description: The newest identification whose data sufficed.
          content:
            application/json:
              schema: {$ref: '#/components/schemas/StoredIdentification'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '404': {$ref: '#/components/responses/NotFound'}
        '429': {$ref: '#/components/responses/TooManyRequests'}
  /api/v1/robots/{id}/identification/job:
    parameters:
      - $ref: '#/components/parameters/RobotId'
    get:
      operationId: robot_identification_job
      tags: [robots]
      summary: The progress of the robot's identification job, or how it ended.
      description: 404 when no identification has run on the robot since the server started.
      responses:
        '200':
          description: The job.
          content:
            application/json:
              schema: {$ref: '#/components/schemas/IdentificationJob'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '404': {$ref: '#/components/responses/NotFound'}
        '429': {$ref: '#/components/responses/TooManyRequests'}
    delete:
      operationId: robot_identification_abort
      tags: [robots]
      summary: Abort the job (the robot gets 0 0; the previous identification stays).
      responses:
        '200':
          description: The job after the abort.
          content:
            application/json:
              schema: {$ref: '#/components/schemas/IdentificationJob'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '404': {$ref: '#/components/responses/NotFound'}
        '429': {$ref: '#/components/responses/TooManyRequests'}
  /api/v1/robots/{id}/identifications:
    parameters:
      - $ref: '#/components/parameters/RobotId'
    get:
      operationId: robot_identifications
      tags: [robots]
      summary: The robot's identification history, newest first.
      responses:
        '200':
          description: The history.
          content:
            application/json:
              schema:
                type: object
                additionalProperties: false
                required: [identifications]
                properties:
                  identifications:
                    type: array
                    items: {$ref: '#/components/schemas/StoredIdentificationWithMeta'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '404': {$ref: '#/components/responses/NotFound'}
        '429': {$ref: '#/components/responses/TooManyRequests'}
  /api/v1/robots/{id}/key:
    parameters:
      - $ref: '#/components/parameters/RobotId'
    post:
      operationId: robot_key_create
      tags: [robots]
      summary: Enroll a robot, known or not yet, with a fresh key (returned this once).
      description: |
        Creates 256 random bits for the id and returns them as hex, once: the key is kept in the
        server's database (an owner-only file) and never returned or logged again. The robot
        answers each connection's `CHALLENGE <nonce>` with
        `HELLO <id> <ticks> [<r> <b>] AUTH <hmac>`, hmac = HMAC-SHA256(key, nonce + " " + id)
        in lower-case hex (`api/robot-protocol.md`). Posting again replaces the key. A robot
        connected without this key (with none, or with the key it replaces) is sent `0 0` and
        dropped; its session faults. The key is committed before the response. No body.
      responses:
        '201':
          description: Enrolled.
          headers:
            Cache-Control:
              description: '`no-store`: the key is not to be kept by caches'
              required: true
              schema: {const: no-store}
          content:
            application/json:
              schema: {$ref: '#/components/schemas/RobotKey'}
        '200':
          description: The key is replaced; the previous one no longer works.
          headers:
            Cache-Control:
              description: '`no-store`: the key is not to be kept by caches'
              required: true
              schema: {const: no-store}
          content:
            application/json:
              schema: {$ref: '#/components/schemas/RobotKey'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '422': {$ref: '#/components/responses/Unprocessable'}
        '429': {$ref: '#/components/responses/TooManyRequests'}
    delete:
      operationId: robot_key_delete
      tags: [robots]
      summary: Revoke the robot's key.
      description: |
        The robot connected with it is sent `0 0` and dropped (its session faults), and it is
        refused from its next connection on. Committed before the response.
      responses:
        '204': {description: Revoked.}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '404': {$ref: '#/components/responses/NotFound'}
        '422': {$ref: '#/components/responses/Unprocessable'}
        '429': {$ref: '#/components/responses/TooManyRequests'}
  /api/v1/configs:
    get:
      operationId: configs_list
      tags: [storage]
      summary: The saved configurations.
      responses:
        '200':
          description: By name.
          content:
            application/json:
              schema:
                type: object
                additionalProperties: false
                required: [configs]
                properties:
                  configs: {type: array, items: {$ref: '#/components/schemas/SavedConfig'}}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '429': {$ref: '#/components/responses/TooManyRequests'}
  /api/v1/configs/{name}:
    parameters:
      - $ref: '#/components/parameters/ConfigName'
    get:
      operationId: config_get
      tags: [storage]
      summary: One saved configuration.
      responses:
        '200':
          description: The configuration.
          content:
            application/json:
              schema: {$ref: '#/components/schemas/SavedConfig'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '404': {$ref: '#/components/responses/NotFound'}
        '429': {$ref: '#/components/responses/TooManyRequests'}
    put:
      operationId: config_put
      tags: [storage]
      summary: Save a configuration under a name (validated as for a session).
      description: A name above 128 characters gives 422.
      requestBody:
        required: true
        content:
          application/json:
            schema: {$ref: '#/components/schemas/Config'}
      responses:
        '200':
          description: Replaced.
          content:
            application/json:
              schema: {$ref: '#/components/schemas/SavedConfig'}
        '201':
          description: Created.
          content:
            application/json:
              schema: {$ref: '#/components/schemas/SavedConfig'}
        '400': {$ref: '#/components/responses/BadRequest'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '413': {$ref: '#/components/responses/ContentTooLarge'}
        '422': {$ref: '#/components/responses/Unprocessable'}
        '429': {$ref: '#/components/responses/TooManyRequests'}
    delete:
      operationId: config_delete
      tags: [storage]
      summary: Delete a saved configuration.
      responses:
        '204': {description: Deleted.}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '404': {$ref: '#/components/responses/NotFound'}
        '429': {$ref: '#/components/responses/TooManyRequests'}
  /api/v1/runs:
    get:
      operationId: runs_list
      tags: [storage]
      summary: The recorded runs (every session's run, recorded as it goes), newest first.
      description: |
        A run is written to disk while it runs, in batches every 250 ms: it is listed from its
        first batch with state `running`, and its `frames` and `metrics` grow batch by batch.
        After a kill -9 or a power loss at most the last half second of frames is missing; the
        next start closes such a run as `stopped` with stop_reason `server_stopped` and the
        metrics of its last recorded frame.
        The server keeps the newest `--max-runs` runs (1000 by default) and at most
        `--max-record-bytes` of frames (8 GiB); the oldest ended runs go first. Each listed run has its config's
        `summary` instead of the config (`GET /api/v1/runs/{id}` has the whole config). Every
        filter given must match.
      parameters:
        - name: mode
          in: query
          required: false
          schema:
            $ref: '#/components/schemas/Mode'
        - name: plant
          in: query
          required: false
          description: the plant as the session named it (`ideal`, `constrained`, `realistic`, `robot`)
          schema:
            type: string
        - name: robot
          in: query
          required: false
          description: a robot id
          schema:
            type: string
        - name: limit
          in: query
          required: false
          description: the newest this many (100 by default)
          schema:
            type: integer
            minimum: 1
            maximum: 1000
      responses:
        '200':
          description: The runs.
          content:
            application/json:
              schema:
                type: object
                additionalProperties: false
                required: [runs]
                properties:
                  runs: {type: array, items: {$ref: '#/components/schemas/RunSummary'}}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '422': {$ref: '#/components/responses/Unprocessable'}
        '429': {$ref: '#/components/responses/TooManyRequests'}
  /api/v1/runs/{id}:
    parameters:
      - $ref: '#/components/parameters/RunId'
    get:
      operationId: run_get
      tags: [storage]
      summary: One run with its config.
      responses:
        '200':
          description: The run.
          content:
            application/json:
              schema: {$ref: '#/components/schemas/Run'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '404': {$ref: '#/components/responses/NotFound'}
        '429': {$ref: '#/components/responses/TooManyRequests'}
  /api/v1/runs/{id}/frames:
    parameters:
      - $ref: '#/components/parameters/RunId'
    get:
      operationId: run_frames
      tags: [storage]
      summary: The run's frames (streamed, chunked).
      responses:
        '200':
          description: Every frame recorded so far, in step order (a running run's too).
          content:
            application/json:
              schema:
                type: object
                additionalProperties: false
                required: [frames]
                properties:
                  frames: {type: array, items: {$ref: '#/components/schemas/Frame'}}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '404': {$ref: '#/components/responses/NotFound'}
        '429': {$ref: '#/components/responses/TooManyRequests'}
  /api/v1/runs/{id}/identification:
    parameters:
      - $ref: '#/components/parameters/RunId'
    post:
      operationId: run_identify
      tags: [storage]
      summary: Fit a recorded run's frames as `ddrive-sim identify RUN.csv` does (not stored).
      description: |
        Each frame's command leaves at its `t`; its measured wheel speeds are the means over
        the step before. The answer is an identification of the run's robot (or of none); a
        run that cannot support the fit has `ok` false and the messages that say why.
      requestBody:
        required: false
        content:
          application/json:
            schema: {type: object, additionalProperties: false}
      responses:
        '200':
          description: The fit.
          content:
            application/json:
              schema: {$ref: '#/components/schemas/RunIdentification'}
        '400': {$ref: '#/components/responses/BadRequest'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '404': {$ref: '#/components/responses/NotFound'}
        '413': {$ref: '#/components/responses/ContentTooLarge'}
        '422': {$ref: '#/components/responses/Unprocessable'}
        '429': {$ref: '#/components/responses/TooManyRequests'}
  /api/v1/runs/{id}/mcap:
    parameters:
      - $ref: '#/components/parameters/RunId'
    get:
      operationId: run_mcap
      tags: [storage]
      summary: The run as an MCAP file, for Foxglove and the MCAP tools.
      description: The channels and records of GET /api/v1/sessions/{id}/mcap, of the stored run (a running one's frames so far), streamed (chunked).
      responses:
        '200':
          description: The MCAP file (Content-Disposition names it run-ID.mcap).
          content:
            application/octet-stream:
              schema: {type: string, description: 'MCAP bytes: magic 0x89 "MCAP0" CR LF first and last.'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '404': {$ref: '#/components/responses/NotFound'}
        '429': {$ref: '#/components/responses/TooManyRequests'}
components:
  securitySchemes:
    bearer:
      type: http
      scheme: bearer
  parameters:
    SessionId:
      name: id
      in: path
      required: true
      description: A session's id (16 hex digits).
      schema: {type: string}
    RobotId:
      name: id
      in: path
      required: true
      description: A robot's id, as its HELLO gave it.
      schema: {type: string}
    RunId:
      name: id
      in: path
      required: true
      description: A recorded run's id; anything but a known positive integer gives 404.
      schema: {type: integer, minimum: 1}
    CompareJobId:
      name: id
      in: path
      required: true
      description: A scorecard job's id (16 hex digits).
      schema: {type: string}
    TuneJobId:
      name: id
      in: path
      required: true
      description: A tune job's id (16 hex digits).
      schema: {type: string}
    ConfigName:
      name: name
      in: path
      required: true
      description: The saved configuration's name.
      schema: {type: string, maxLength: 128}
    token:
      name: token
      in: query
      required: false
      description: The server's token, for WebSocket upgrades from browsers.
      schema: {type: string}
  responses:
    BadRequest:
      description: The body is not JSON (or is missing where one is required).
      content:
        application/problem+json:
          schema: {$ref: '#/components/schemas/Problem'}
    Unauthorized:
      description: 'Missing or wrong token; `WWW-Authenticate: Bearer`.'
      headers:
        WWW-Authenticate:
          description: '`Bearer`'
          required: true
          schema: {type: string}
      content:
        application/problem+json:
          schema: {$ref: '#/components/schemas/Problem'}
    Forbidden:
      description: A WebSocket upgrade from another origin.
      content:
        application/problem+json:
          schema: {$ref: '#/components/schemas/Problem'}
    NotFound:
      description: No such session, robot, calibration, job, saved config, run or scorecard job.
      content:
        application/problem+json:
          schema: {$ref: '#/components/schemas/Problem'}
    Conflict:
      description: The resource's state does not allow the request (the detail says why).
      content:
        application/problem+json:
          schema: {$ref: '#/components/schemas/Problem'}
    ContentTooLarge:
      description: The request body is above `--body-limit` (the server does not read it).
      content:
        application/problem+json:
          schema: {$ref: '#/components/schemas/Problem'}
    Unprocessable:
      description: A field is missing, unknown, of the wrong type or out of range; `pointer` names it.
      content:
        application/problem+json:
          schema: {$ref: '#/components/schemas/Problem'}
    UpgradeRequired:
      description: 'A WebSocket route reached without an upgrade; `Upgrade: websocket`.'
      headers:
        Upgrade:
          description: '`websocket`'
          required: true
          schema: {type: string}
      content:
        application/problem+json:
          schema: {$ref: '#/components/schemas/Problem'}
    Misdirected:
      description: The Host header does not name this server.
      content:
        application/problem+json:
          schema: {$ref: '#/components/schemas/Problem'}
    TooManyRequests:
      description: |
        Above the client's request rate, at the session cap (creating a session), or with two
        scorecard jobs running (starting one); `Retry-After` [s].
      headers:
        Retry-After:
          description: '[s] until a request may succeed'
          required: true
          schema: {type: integer}
      content:
        application/problem+json:
          schema: {$ref: '#/components/schemas/Problem'}
  schemas:
    # ---- errors -------------------------------------------------------------------------
    Problem:
      type: object
      description: An RFC 9457 problem document.
      additionalProperties: false
      required: [type, title, status, detail]
      properties:
        type: {const: 'about:blank'}
        title: {type: string, description: the status's reason phrase}
        status: {type: integer, minimum: 400, maximum: 599, description: the HTTP status}
        detail: {type: string, description: 'what is wrong, for a human'}
        pointer:
          type: string
          description: JSON pointer of the offending field in the request body, when there is one
        errors:
          type: array
          description: the same pointer and detail, in RFC 9457's example form
          minItems: 1
          items:
            type: object
            additionalProperties: false
            required: [pointer, detail]
            properties:
              pointer: {type: string}
              detail: {type: string}
    # ---- the config ---------------------------------------------------------------------
    Rate:
      description: Times real time, or as fast as possible.
      oneOf:
        - enum: [1, 2, 10]
        - const: max
    Mode:
      description: '`trajectory`: track a timed reference; `path`: visit waypoints in order.'
      enum: [trajectory, path]
    StateWeight:
      description: Q, on (x, y, theta) errors; a diagonal (3 numbers) or the full symmetric 3x3 as rows.
      oneOf:
        - type: array
          minItems: 3
          maxItems: 3
          items: {type: number}
        - type: array
          minItems: 3
          maxItems: 3
          items: {type: array, minItems: 3, maxItems: 3, items: {type: number}}
    InputWeight:
      description: R, on (v, omega); a diagonal (2 numbers) or the full symmetric 2x2 as rows.
      oneOf:
        - type: array
          minItems: 2
          maxItems: 2
          items: {type: number}
        - type: array
          minItems: 2
          maxItems: 2
          items: {type: array, minItems: 2, maxItems: 2, items: {type: number}}
    CurveName:
      description: A curve of GET /api/v1/curves.
      enum: ['1', t, 't^2', 'sqrt(t)', sin, cos, triangle, 'exp(-t)']
    Curve:
      type: object
      description: One axis of a trajectory, amplitude * f(frequency * t).
      additionalProperties: false
      properties:
        curve: {$ref: '#/components/schemas/CurveName'}
        amplitude: {type: number, minimum: -1000000, maximum: 1000000, description: '[m]'}
        frequency: {type: number, minimum: -1000, maximum: 1000, description: '[1/s], multiplies t'}
    MotorDirection:
      type: object
      description: The command map of one wheel and direction, n = round(omega * slope + sign(omega) * L).
      additionalProperties: false
      properties:
        slope: {type: number, exclusiveMinimum: 0, description: '[counts per rad/s]'}
        deadband: {type: number, minimum: 0, exclusiveMaximum: 255, description: 'L [counts]'}
    WheelMotor:
      type: object
      description: One wheel's map; slope and deadband here apply to both directions.
      additionalProperties: false
      properties:
        slope: {type: number, exclusiveMinimum: 0, description: '[counts per rad/s]'}
        deadband: {type: number, minimum: 0, exclusiveMaximum: 255, description: 'L [counts]'}
        forward: {$ref: '#/components/schemas/MotorDirection'}
        reverse: {$ref: '#/components/schemas/MotorDirection'}
    Motor:
      type: object
      description: |
        Layered: slope and deadband here apply to every wheel and direction, a wheel's to both
        of its directions, a direction's to itself. The server echoes either the one pair or
        every wheel and direction.
      additionalProperties: false
      properties:
        slope: {type: number, exclusiveMinimum: 0, description: '[counts per rad/s]'}
        deadband: {type: number, minimum: 0, exclusiveMaximum: 255, description: 'L [counts]'}
        left: {$ref: '#/components/schemas/WheelMotor'}
        right: {$ref: '#/components/schemas/WheelMotor'}
    Config:
      type: object
      additionalProperties: false
      description: |
        The run configuration shared with ddrive-sim. Every field is optional and takes its
        default when absent. Unknown fields, wrong types, non-finite numbers and out-of-range
        values give 422 naming the field.
      properties:
        mode: {$ref: '#/components/schemas/Mode'}
        dt: {type: number, minimum: 0.001, maximum: 1, description: 'Ts [s], default 0.05'}
        duration: {type: number, exclusiveMinimum: 0, maximum: 86400, description: '[s], default 20'}
        robot:
          type: object
          additionalProperties: false
          properties:
            wheel_radius: {type: number, exclusiveMinimum: 0, maximum: 10, description: 'r [m]'}
            half_track:
              type: number
              exclusiveMinimum: 0
              maximum: 10
              description: R [m], half the distance between the wheels
        initial_pose:
          type: object
          additionalProperties: false
          properties:
            x: {type: number, minimum: -1000000, maximum: 1000000, description: '[m]'}
            y: {type: number, minimum: -1000000, maximum: 1000000, description: '[m]'}
            theta:
              type: number
              minimum: -3.141592653589793
              maximum: 3.141592653589793
              description: '[rad]'
        lqr:
          type: object
          additionalProperties: false
          description: Q symmetric positive semidefinite with a positive diagonal, R symmetric positive definite.
          properties:
            q: {$ref: '#/components/schemas/StateWeight'}
            r: {$ref: '#/components/schemas/InputWeight'}
            integral:
              description: Integral action (LQI); absent (or null) for none, as in the report.
              oneOf:
                - $ref: '#/components/schemas/IntegralConfig'
                - type: 'null'
        trajectory:
          type: object
          additionalProperties: false
          description: Both axes `1` make a constant point, approached at point_speed.
          properties:
            x: {$ref: '#/components/schemas/Curve'}
            y: {$ref: '#/components/schemas/Curve'}
            point_speed: {type: number, exclusiveMinimum: 0, maximum: 100, description: '[m/s]'}
            time_scaling: {$ref: '#/components/schemas/TimeScaling'}
            align:
              description: The start's turn in place; absent (or null) for none, as in the report.
              oneOf:
                - $ref: '#/components/schemas/AlignConfig'
                - type: 'null'
        path:
          type: object
          additionalProperties: false
          properties:
            waypoints:
              type: array
              description: '[x, y] pairs [m], visited in order'
              minItems: 1
              maxItems: 10000
              items:
                type: array
                minItems: 2
                maxItems: 2
                items: {type: number, minimum: -1000000, maximum: 1000000}
            speed:
              type: number
              exclusiveMinimum: 0
              maximum: 100
              description: '[m/s] V_d (the top speed of the cross-track follower)'
            follower:
              description: |
                `heading`: the report's, the heading steered towards the next waypoint at
                constant speed; `crosstrack`: the polyline followed (corners rounded within the
                tolerance), slowing for turns
              enum: [heading, crosstrack]
            margin:
              type: number
              exclusiveMinimum: 0
              maximum: 1
              description: the share of the wheel limits a turn may ask for (crosstrack), default 0.85
            max_accel:
              type: number
              exclusiveMinimum: 0
              maximum: 100
              description: '[m/s^2] along the path (crosstrack), default 0.5'
        tolerance:
          type: number
          exclusiveMinimum: 0
          maximum: 1000000
          description: '[m] within which a point or waypoint counts as reached'
        constraints:
          type: object
          additionalProperties: false
          description: The constrained plant (integer commands, stall in the deadband, cap at +-255).
          properties:
            enabled: {type: boolean}
            motor: {$ref: '#/components/schemas/Motor'}
            allocation:
              description: |
                How a wheel command beyond its limit comes back within it: `clip` each wheel
                alone (the report; the curvature bends), `desaturate` both by one factor (the
                curvature kept), `turn_first` (the turn kept, the forward speed shed first)
              enum: [clip, desaturate, turn_first]
        plant:
          description: The realistic plant; absent (or null) for the report's ideal or constrained one.
          oneOf:
            - $ref: '#/components/schemas/PlantConfig'
            - type: 'null'
        control: {$ref: '#/components/schemas/ControlConfig'}
        twin:
          description: The robot's twin; absent (or null) for none.
          oneOf:
            - $ref: '#/components/schemas/TwinConfig'
            - type: 'null'
    TwinConfig:
      type: object
      additionalProperties: false
      description: |
        On a session bound to a robot: a simulated plant fed the commands the robot is sent,
        put back on the robot's measured pose every `window` seconds; its frames carry
        `x_twin`, `y_twin`, `theta_twin` and `twin_error`, its summary `twin_error_mean` and
        `twin_error_max`. On a bound session the config's `plant` is the twin's:
        `{"robot": ID}` that robot's identified plant (with the identification's motor map),
        absent the nominal plant (the session's motor map, no lag). Ignored on a simulated
        session.
      properties:
        window:
          type: number
          exclusiveMinimum: 0
          maximum: 600
          description: '[s] between re-anchorings on the measured pose, default 2; shorter than dt re-anchors every step'
    ControlConfig:
      type: object
      additionalProperties: false
      description: The control law, and the controller's belief about the robot.
      properties:
        law:
          description: |
            `lqr`: the report's LQR (LQI with `lqr.integral`), the default; `mpc`: linear
            time-varying MPC along a moving reference: over `horizon` steps of the reference's
            linearization it chooses the wheel speeds within the motor map's exact limits (per
            wheel and direction; none when constraints are off), stage weights `lqr.q` and
            `lqr.r`, terminal cost the DARE's P, by a box-constrained QP warm-started from the
            last step's answer. Under MPC `constraints.allocation` applies only to fallback
            steps: a step whose QP does not converge within `max_iterations`, or whose answer is
            not finite, takes the LQR law's command with that allocation (frames:
            `mpc_fallback`; summary: `mpc_fallbacks`). On a path or a constant point it plans
            along the follower's reference ahead (the cross-track follower's path at its speed
            profile; a waypoint or point headed for stands still over the horizon). With
            `lqr.integral` the plan's state gains LQI's integrals (stage weight `lqr.integral.q`,
            terminal cost the augmented DARE's P, LQI's anti-windup), and fallback steps take
            the integrating law. With `model` the prediction has the
            wheels' lag as states and starts where the command lands (after the commands in
            flight), its terminal cost the lag model's DARE; fallback steps take the model's
            lag- and latency-aware LQR law.
          enum: [lqr, mpc]
        horizon: {type: integer, minimum: 1, maximum: 100, description: '[steps] MPC''s prediction horizon, default 20'}
        max_iterations: {type: integer, minimum: 1, maximum: 100000, description: 'MPC''s QP iterations per step before it falls back to the LQR law, default 30'}
        model:
          description: |
            The robot's dynamics as the controller believes them; absent (or null) for the
            report's kinematic model. `"robot"` is a robot's identified model: its wheels' lag
            (the mean of the two time constants) and its dead time from the identification in
            use (`GET /api/v1/robots/{id}/identification`), of the robot the session is bound to,
            else of the robot `plant.robot` names (simulate, the scorecard's scenarios and
            variants); the config echoed back holds the numbers. Refused (422 at
            /control/model) with no robot to take it from, or a robot that is unknown or has no
            identification. Binding a session to an identified robot makes its model the
            default: a config without `model` takes the robot's numbers at the bind (an explicit
            `{"motor_lag": 0, "latency": 0}` keeps the report's law); a robot without an
            identification, and every unbound session, keep the report's kinematic model.
          oneOf:
            - $ref: '#/components/schemas/ControlModel'
            - type: string
              enum: [robot]
            - type: 'null'
    ControlModel:
      type: object
      additionalProperties: false
      description: |
        The wheels' first-order lag and the command's latency, as the realistic plant has them
        (`plant.motor_lag`, `plant.latency`). With them the LQR law acts on the pose predicted
        for the moment its command reaches the wheels (from the commands still in flight and the
        wheels' lag state), and its gain is designed with the wheel speeds as states. Both zero
        (the defaults) is the report's law, frame for frame.
      properties:
        motor_lag: {type: number, minimum: 0, maximum: 1, description: '[s] time constant of each wheel''s speed, default 0'}
        latency: {type: number, minimum: 0, maximum: 1, description: '[s] from a command leaving the controller to the wheels, default 0'}
    TimeScaling:
      type: object
      additionalProperties: false
      description: |
        How fast the reference runs along its curve: tau, the curve's own time, against t.
        With scaling, `duration` is how much of the curve to follow, in tau.
      properties:
        mode:
          description: |
            `none`: the curve's own timing (the report); `uniform`: one slow-down factor, so
            that the peak wheel demand is margin x its limit; `auto`: per point, as fast as the
            wheel limits x margin and max_accel allow, never faster than the curve
          enum: [none, uniform, auto]
        margin: {type: number, exclusiveMinimum: 0, maximum: 1, description: 'share of each wheel''s limit the reference may ask for, default 0.85'}
        max_accel: {type: number, exclusiveMinimum: 0, maximum: 100, description: '[m/s^2] along the path (auto), default 0.5'}
    AlignConfig:
      type: object
      additionalProperties: false
      description: |
        Before a moving reference starts, the robot turns in place to the curve's initial
        direction of travel (or its reverse, whichever is nearer) while the reference waits
        at tau = 0: omega = -clamp(gain x heading error, +-max_omega). Frames of the turn have
        tau 0 and v 0; the run's time counts it.
      properties:
        tolerance: {type: number, exclusiveMinimum: 0, maximum: 3.141592653589793, description: '[rad] the heading error at which the reference starts, default 0.05'}
        gain: {type: number, exclusiveMinimum: 0, description: '[1/s] at most 1 / dt, default 4'}
        max_omega: {type: number, exclusiveMinimum: 0, maximum: 100, description: '[rad/s] default 2'}
        timeout: {type: number, exclusiveMinimum: 0, maximum: 86400, description: '[s] the reference starts then, whatever the heading; default 5'}
    IntegralConfig:
      type: object
      additionalProperties: false
      description: The error state gains the integrals of the along-track and cross-track position errors, in the desired pose's frame.
      properties:
        q:
          type: array
          description: their weights in Q, [along, cross], default [0.5, 0.5]
          minItems: 2
          maxItems: 2
          items: {type: number, exclusiveMinimum: 0, maximum: 1000000}
        limit: {type: number, exclusiveMinimum: 0, maximum: 1000, description: '[m s] bound on each integral, default 0.5'}
        anti_windup:
          description: '`conditional`: no integration while a wheel saturates, and the clamp; `clamp`: only the bound; `none`'
          enum: [conditional, clamp, none]
    PlantConfig:
      type: object
      additionalProperties: false
      description: |
        The robot as it really is: each wheel's target speed (the command, times its motor
        gain) arrives `latency` later and the wheel follows it with a first-order lag; white
        speed noise per wheel and step; the true pose moves with the true radii; the measured
        pose is odometry from quantized encoders with the nominal geometry, or the true pose
        through a noisy external sensor. Pairs are [left, right]. Every random draw comes from
        `seed`: the same config gives the same run.
      properties:
        motor_lag:
          description: '[s] time constant of both wheels as one number, or [left, right]; 0 for none'
          oneOf:
            - {type: number, minimum: 0, maximum: 1}
            - {type: array, minItems: 2, maxItems: 2, items: {type: number, minimum: 0, maximum: 1}}
        latency: {type: number, minimum: 0, maximum: 1, description: '[s] from a command to the wheels, 0 for none'}
        encoder_ticks: {type: integer, minimum: 0, maximum: 1000000, description: '[ticks per wheel revolution], 0 for exact angles'}
        motor_gain:
          type: array
          description: actual / mapped wheel speed, [left, right]
          minItems: 2
          maxItems: 2
          items: {type: number, minimum: 0, maximum: 2}
        wheel_radius_scale:
          type: array
          description: true radius / the controller's radius, [left, right]
          minItems: 2
          maxItems: 2
          items: {type: number, exclusiveMinimum: 0, maximum: 2}
        wheel_speed_noise: {type: number, minimum: 0, maximum: 100, description: '[rad/s] standard deviation per wheel and step'}
        pose_source:
          description: '`odometry` from the encoders (a robot''s ENC), or `external`: the true pose through the sensor''s noise (a robot''s POSE)'
          enum: [odometry, external]
        pose_noise:
          type: array
          description: '[m, rad] the external sensor''s standard deviations'
          minItems: 2
          maxItems: 2
          items: {type: number, minimum: 0}
        seed: {type: integer, minimum: 0, maximum: 9007199254740992, description: 'of every random draw (at most 2^53)'}
        robot:
          type: string
          description: |
            A robot's identified plant (GET /api/v1/robots/{id}/identification, its `plant`),
            the other fields given here in its place; the config echoed back holds the
            resolved numbers. An unknown robot, or one without an identification, is refused
            at /plant/robot.
    EffectivePlantConfig:
      description: A PlantConfig as the server holds it, every field present.
      allOf:
        - $ref: '#/components/schemas/PlantConfig'
        - type: object
          required: [motor_lag, latency, encoder_ticks, motor_gain, wheel_radius_scale, wheel_speed_noise, pose_source, pose_noise, seed]
    ConfigPatch:
      description: |
        A JSON merge patch of a Config (RFC 7396): the fields to change, nested as in the
        Config; the result is validated as a whole.
      type: object
    EffectiveConfig:
      description: A Config as the server holds it, every field present (`plant` on the realistic plant only).
      allOf:
        - $ref: '#/components/schemas/Config'
        - type: object
          required: [mode, dt, duration, robot, initial_pose, lqr, trajectory, path, tolerance, constraints, control]
          properties:
            plant: {$ref: '#/components/schemas/EffectivePlantConfig'}
    # ---- frames and metrics -------------------------------------------------------------
    Gain:
      description: An LQR gain, 2x3 as its rows [[k11, k12, k13], [k21, k22, k23]]; u = -K e.
      type: array
      minItems: 2
      maxItems: 2
      items: {type: array, minItems: 3, maxItems: 3, items: {type: number}}
    Frame:
      type: object
      description: One control step k. CSV uses the same names, the gain as k11..k23.
      additionalProperties: false
      required:
        - step
        - t
        - x
        - y
        - theta
        - x_ref
        - y_ref
        - theta_ref
        - error
        - v
        - omega
        - omega_left
        - omega_right
        - cmd_left
        - cmd_right
        - saturated
        - waypoint
        - k
        - spectral_radius
        - measured_left
        - measured_right
        - tau
      properties:
        step: {type: integer, minimum: 0, description: the step index k}
        t: {type: number, minimum: 0, description: '[s] k * Ts'}
        x: {type: number, description: '[m] the measured pose the step controlled from'}
        y: {type: number, description: '[m]'}
        theta: {type: number, description: '[rad]'}
        x_ref: {type: number, description: '[m] the reference point (trajectory) or the current waypoint (path)'}
        y_ref: {type: number, description: '[m]'}
        theta_ref: {type: number, description: '[rad] the reference heading'}
        error: {type: number, minimum: 0, description: '[m] from the robot to the reference point or current waypoint'}
        v: {type: number, description: '[m/s] commanded linear speed'}
        omega: {type: number, description: '[rad/s] commanded angular speed'}
        omega_left: {type: number, description: '[rad/s] commanded left wheel speed'}
        omega_right: {type: number, description: '[rad/s] commanded right wheel speed'}
        cmd_left: {type: integer, minimum: -255, maximum: 255, description: '[counts] left wheel command'}
        cmd_right: {type: integer, minimum: -255, maximum: 255, description: '[counts] right wheel command'}
        saturated: {type: boolean, description: a wheel command was capped at +-255 (constrained plant)}
        waypoint: {type: integer, minimum: -1, description: 'the waypoint tracked, -1 for trajectories'}
        k: {$ref: '#/components/schemas/Gain'}
        spectral_radius: {type: number, minimum: 0, description: 'the largest |eigenvalue| of A - B K'}
        measured_left:
          type: number
          description: |
            [rad/s] the left wheel speed that moved the robot into this pose: the simulated
            plant's (stalled and capped under constraints), or the robot's encoders
        measured_right: {type: number, description: '[rad/s] the same, right wheel'}
        tau: {type: number, minimum: 0, description: '[s] the reference curve''s own time (t without time scaling)'}
        x_true:
          type: number
          description: '[m] where the robot truly was, on the realistic plant only (x is what the controller measured)'
        y_true: {type: number, description: '[m] the same, realistic plant only'}
        theta_true: {type: number, description: '[rad] the same, realistic plant only'}
        mpc_iterations: {type: integer, minimum: 0, description: 'under control.law mpc only: the step''s QP iterations'}
        mpc_fallback: {type: boolean, description: 'under control.law mpc only: the QP did not converge (or was not finite), so the LQR law with the configured allocation gave the command'}
        mpc_path:
          type: array
          maxItems: 8
          description: '[m] under control.law mpc only, JSON only (not in CSV), absent on a fallback step: the plan''s path for drawing, the positions the planned wheel speeds lead to (with control.model''s lag, from where the command lands), every 4th step of the horizon (every ceil(horizon / 8)-th beyond 32) and its last, to 0.1 mm'
          items: {type: array, minItems: 2, maxItems: 2, items: {type: number}}
        x_twin: {type: number, description: '[m] with the robot''s twin only: the twin''s pose for this step, before it is put back on the measured pose'}
        y_twin: {type: number, description: '[m] the same, with the twin only'}
        theta_twin: {type: number, description: '[rad] the same, with the twin only'}
        twin_error: {type: number, minimum: 0, description: '[m] with the twin only: the distance from the measured pose (x, y) to the twin''s'}
    StopReason:
      description: Why a run ended by itself; null while it runs and when it was stopped by request.
      enum: [duration, reached, fault, null]
    Feasibility:
      description: The wheel speeds a reference asks for against the motor map's limits.
      type: object
      additionalProperties: false
      required: [feasible, peak_ratio, worst_t, worst_wheel, worst_demand, worst_limit, infeasible_fraction, uniform_time_scale, scaled_peak_ratio]
      properties:
        feasible:
          type: boolean
          description: peak_ratio <= 1
        peak_ratio:
          type: number
          minimum: 0
          description: the largest wheel demand over its limit along the run
        worst_t:
          type: number
          description: "[s] where it happens, in the reference's own time"
        worst_wheel:
          enum: [left, right]
        worst_demand:
          type: number
          description: "[rad/s] the demand there, signed"
        worst_limit:
          type: number
          description: "[rad/s] the limit there (omega_255 of that wheel and direction)"
        infeasible_fraction:
          type: number
          minimum: 0
          maximum: 1
          description: share of the steps with a demand above its limit
        uniform_time_scale:
          type: number
          minimum: 1
          description: "the slow-down a uniform time scaling needs: max(1, peak_ratio / trajectory.time_scaling.margin)"
        scaled_peak_ratio:
          type: number
          minimum: 0
          description: the peak once the config's time scaling is applied (peak_ratio without)
    Metrics:
      type: object
      description: The run's summary, as ddrive-sim prints it.
      additionalProperties: false
      required:
        - steps
        - mean_error
        - rms_error
        - max_error
        - mean_error_after_2s
        - final_error
        - saturated_fraction
        - effort
        - smoothness
        - path_deviation_rms
        - waypoints_reached
        - waypoint_count
        - time_to_finish
        - stop_reason
      properties:
        steps: {type: integer, minimum: 0, description: frames recorded}
        mean_error: {type: number, minimum: 0, description: '[m] over the run'}
        rms_error: {type: number, minimum: 0, description: '[m] root mean square over the run'}
        max_error: {type: number, minimum: 0, description: '[m]'}
        mean_error_after_2s: {type: number, minimum: 0, description: '[m] over t >= 2 s (0 when shorter)'}
        final_error: {type: number, minimum: 0, description: '[m] at the last step'}
        saturated_fraction: {type: number, minimum: 0, maximum: 1, description: share of steps with a capped command}
        effort: {type: number, minimum: 0, description: 'mean of V^2 + omega^2 [m^2/s^2 + rad^2/s^2] over the commanded steps'}
        smoothness: {type: number, minimum: 0, description: '[rad/s^2] mean |omega[k] - omega[k-1]| / dt'}
        path_deviation_rms:
          type: [number, 'null']
          minimum: 0
          description: |
            [m] path mode: the RMS distance from the robot to the polyline of the waypoints
            (the segments into and out of the waypoint tracked) before the goal; else null
        waypoints_reached: {type: integer, minimum: 0, description: 'path: waypoints; point: 1 once reached'}
        waypoint_count: {type: integer, minimum: 0, description: 'path: waypoints; point: 1; else 0'}
        time_to_finish: {type: [number, 'null'], minimum: 0, description: '[s] when the point or last waypoint was reached'}
        stop_reason:
          description: '`none` while the run goes on or after a stop by request; `server_stopped` in a run record the server''s stop (or a crash) cut short'
          enum: [none, duration, reached, fault, server_stopped]
        mpc_fallbacks: {type: integer, minimum: 0, description: 'steps the MPC law handed to the LQR law (0 under lqr)'}
        twin_error_mean: {type: number, minimum: 0, description: '[m] with the robot''s twin only: the mean of the frames'' twin_error'}
        twin_error_max: {type: number, minimum: 0, description: '[m] with the twin only: the largest twin_error'}
        fault: {type: string, description: 'what faulted the run (a session''s metrics, when stop_reason is fault)'}
    # ---- sessions -----------------------------------------------------------------------
    SessionState:
      enum: [created, running, paused, finished, stopped, faulted]
    SessionStatus:
      description: What a state change says; part of SessionSummary and the state message.
      type: object
      required: [id, state, rate, step, stop_reason, fault, robot]
      properties:
        id: {type: string}
        state: {$ref: '#/components/schemas/SessionState'}
        rate: {$ref: '#/components/schemas/Rate'}
        step: {type: integer, minimum: 0, description: frames recorded so far}
        stop_reason: {$ref: '#/components/schemas/StopReason'}
        fault: {type: [string, 'null'], description: 'what faulted the run, when stop_reason is fault'}
        robot: {type: [string, 'null'], description: the bound robot's id}
    SessionFields:
      description: The summary's fields beyond its status.
      type: object
      required: [mode, plant, total_steps, saturated_fraction, saturated_recent, link, frame]
      properties:
        mode: {$ref: '#/components/schemas/Mode'}
        plant:
          description: what the session drives
          enum: [ideal, constrained, realistic, robot]
        total_steps: {type: integer, minimum: 0, description: duration / dt}
        saturated_fraction:
          type: number
          minimum: 0
          maximum: 1
          description: "share of the steps so far with a wheel command capped at +-255 (the metrics' saturated_fraction of the run so far), 0 without steps"
        saturated_recent:
          type: number
          minimum: 0
          maximum: 1
          description: the same share over the last 20 steps (1 s at Ts = 0.05 s; fewer at the start of a run), 0 without steps
        link:
          description: the robot link of a robot-bound session; null for a simulated one
          oneOf:
            - $ref: '#/components/schemas/LinkFigures'
            - type: 'null'
        frame:
          description: the latest frame, or null before the first step
          oneOf:
            - $ref: '#/components/schemas/Frame'
            - type: 'null'
    LinkFigures:
      description: What the fleet summary shows of a robot's link.
      type: object
      additionalProperties: false
      required: [connected, command_latency_ms, line_rate]
      properties:
        connected: {type: boolean}
        command_latency_ms:
          type: [number, 'null']
          description: "[ms] CMD sent -> ENC applied, mean; null until measured"
        line_rate:
          type: number
          description: "[lines/s] received from the robot"
    SessionSummary:
      type: object
      unevaluatedProperties: false
      allOf:
        - $ref: '#/components/schemas/SessionStatus'
        - $ref: '#/components/schemas/SessionFields'
    Session:
      description: The summary with the config, its reference's feasibility and the metrics so far.
      type: object
      unevaluatedProperties: false
      allOf:
        - $ref: '#/components/schemas/SessionStatus'
        - $ref: '#/components/schemas/SessionFields'
        - type: object
          required: [config, feasibility, metrics]
          properties:
            config: {$ref: '#/components/schemas/EffectiveConfig'}
            feasibility: {$ref: '#/components/schemas/Feasibility'}
            metrics: {$ref: '#/components/schemas/Metrics'}
    # ---- robots -------------------------------------------------------------------------
    Robot:
      type: object
      additionalProperties: false
      required:
        - id
        - transport
        - connected
        - peer
        - last_seen
        - ticks_per_rev
        - geometry
        - link
        - calibration
        - driver
        - session
        - pose
        - wheel_speeds
        - has_key
        - authenticated
      properties:
        id: {type: string}
        transport: {enum: [tcp, serial]}
        connected: {type: boolean}
        peer: {type: [string, 'null'], description: 'address:port or device, while connected'}
        last_seen: {type: integer, description: '[ms since the Unix epoch], now while connected'}
        ticks_per_rev: {type: integer, minimum: 0, description: '[counts] per wheel revolution'}
        geometry:
          type: object
          additionalProperties: false
          required: [wheel_radius, half_track, announced]
          properties:
            wheel_radius: {type: number, exclusiveMinimum: 0, description: '[m]'}
            half_track: {type: number, exclusiveMinimum: 0, description: '[m]'}
            announced: {type: boolean, description: given in HELLO (else the defaults)}
        link:
          type: object
          additionalProperties: false
          required: [line_rate, lines, malformed, commands, dropped, command_latency_ms, max_command_latency_ms]
          properties:
            line_rate: {type: number, minimum: 0, description: '[lines/s] received'}
            lines: {type: integer, minimum: 0, description: lines received}
            malformed: {type: integer, minimum: 0, description: 'malformed, overlong or binary lines dropped'}
            commands: {type: integer, minimum: 0, description: CMD lines sent}
            dropped: {type: integer, minimum: 0, description: lines not sent (write queue full)}
            command_latency_ms:
              type: [number, 'null']
              minimum: 0
              description: '[ms] CMD sent to ENC applied, a moving mean; null until measured'
            max_command_latency_ms: {type: number, minimum: 0, description: '[ms]'}
        calibration:
          description: the calibration in use, or null
          oneOf:
            - $ref: '#/components/schemas/RobotCalibrationInUse'
            - type: 'null'
        driver: {type: [string, 'null'], description: '"session", "calibration" or "identification", or null'}
        session: {type: [string, 'null'], description: the id of the session bound to the robot}
        pose:
          type: object
          description: from odometry (or the robot's POSE lines)
          additionalProperties: false
          required: [x, y, theta]
          properties:
            x: {type: number, description: '[m]'}
            y: {type: number, description: '[m]'}
            theta: {type: number, description: '[rad]'}
        wheel_speeds:
          type: object
          description: measured by the encoders
          additionalProperties: false
          required: [left, right]
          properties:
            left: {type: number, description: '[rad/s]'}
            right: {type: number, description: '[rad/s]'}
        has_key: {type: boolean, description: 'enrolled: POST /api/v1/robots/{id}/key gave it a key'}
        authenticated: {type: boolean, description: connected over a link that proved the key}
    MotorCalibration:
      type: object
      description: One wheel and direction, as measured (or set by hand).
      additionalProperties: false
      required: [omega_255, deadband, slope, intercept, residual, samples]
      properties:
        omega_255: {type: number, description: '[rad/s] at command 255'}
        deadband: {type: number, description: 'L [counts], the largest command that stalls'}
        slope: {type: number, description: '[counts per rad/s]'}
        intercept: {type: number, description: '[counts] of the fit'}
        residual: {type: number, minimum: 0, description: '[rad/s] RMS of the fit'}
        samples: {type: integer, minimum: 0, description: points of the fit}
    WheelCalibration:
      type: object
      additionalProperties: false
      required: [forward, reverse]
      properties:
        forward: {$ref: '#/components/schemas/MotorCalibration'}
        reverse: {$ref: '#/components/schemas/MotorCalibration'}
    CalibrationFields:
      description: Per wheel and direction.
      type: object
      required: [left, right]
      properties:
        left: {$ref: '#/components/schemas/WheelCalibration'}
        right: {$ref: '#/components/schemas/WheelCalibration'}
    StoredFields:
      description: Where a stored calibration came from.
      type: object
      required: [id, created, age_s]
      properties:
        id: {type: integer, minimum: 0, description: 'in the store, 0 when not stored'}
        created: {type: integer, description: '[ms since the Unix epoch]'}
        age_s: {type: number, description: '[s] since created'}
    RobotCalibrationInUse:
      description: A robot's calibration as GET /api/v1/robots/{id} shows it.
      type: object
      unevaluatedProperties: false
      allOf:
        - $ref: '#/components/schemas/CalibrationFields'
        - $ref: '#/components/schemas/StoredFields'
    RobotCalibration:
      description: The calibration in use, with the robot's id.
      type: object
      unevaluatedProperties: false
      allOf:
        - $ref: '#/components/schemas/CalibrationFields'
        - $ref: '#/components/schemas/StoredFields'
        - type: object
          required: [robot]
          properties:
            robot: {type: string}
    StoredCalibration:
      description: One calibration of the history, with what the store kept beside it.
      type: object
      unevaluatedProperties: false
      allOf:
        - $ref: '#/components/schemas/CalibrationFields'
        - $ref: '#/components/schemas/StoredFields'
        - type: object
          required: [robot, meta]
          properties:
            robot: {type: string}
            meta:
              description: |
                `{"source": "manual"}` for a calibration set by hand, else the job's
                `measurements` and `options`.
              type: object
    MotorCalibrationInput:
      type: object
      description: One wheel and direction; what is absent follows from slope and deadband.
      required: [slope, deadband]
      properties:
        slope: {type: number, exclusiveMinimum: 0, description: '[counts per rad/s]'}
        deadband: {type: number, minimum: 0, exclusiveMaximum: 255, description: 'L [counts]'}
        omega_255: {type: number, description: '[rad/s] at 255, default from slope and deadband'}
        intercept: {type: number, description: '[counts], default the deadband'}
        residual: {type: number, description: '[rad/s], default 0'}
        samples: {type: integer, description: default 0}
    CalibrationInput:
      type: object
      description: |
        Per wheel and direction; other fields are ignored, so what GET gives can be PUT
        back.
      required: [left, right]
      properties:
        left:
          type: object
          required: [forward, reverse]
          properties:
            forward: {$ref: '#/components/schemas/MotorCalibrationInput'}
            reverse: {$ref: '#/components/schemas/MotorCalibrationInput'}
        right:
          type: object
          required: [forward, reverse]
          properties:
            forward: {$ref: '#/components/schemas/MotorCalibrationInput'}
            reverse: {$ref: '#/components/schemas/MotorCalibrationInput'}
    CalibrationOptions:
      type: object
      additionalProperties: false
      properties:
        settle_time: {type: number, minimum: 0.05, maximum: 10, description: '[s] default 0.4'}
        measure_time: {type: number, minimum: 0.1, maximum: 10, description: '[s] default 0.6'}
        fit_points: {type: integer, minimum: 2, maximum: 64, description: default 8}
        stall_speed:
          type: number
          exclusiveMinimum: 0
          maximum: 5
          description: '[rad/s] below this a wheel stalls, default 0.12'
        min_omega_255:
          type: number
          exclusiveMinimum: 0
          maximum: 100
          description: '[rad/s] a wheel slower at 255 never moves, default 0.5'
    CalibrationJob:
      type: object
      additionalProperties: false
      required: [robot, state, progress, phase, measurements, started, finished, reason, calibration_id, options]
      properties:
        robot: {type: string}
        state: {enum: [running, saving, done, failed]}
        progress: {type: number, minimum: 0, maximum: 1}
        phase: {type: string, description: the procedure's current step}
        measurements: {type: integer, minimum: 0}
        started: {type: integer, description: '[ms since the Unix epoch]'}
        finished: {type: [integer, 'null'], description: '[ms since the Unix epoch]'}
        reason: {type: [string, 'null'], description: why it failed}
        calibration_id: {type: [integer, 'null'], description: the stored result's id once done}
        options:
          description: the options it runs with, every one
          allOf:
            - $ref: '#/components/schemas/CalibrationOptions'
            - type: object
              required: [settle_time, measure_time, fit_points, stall_speed, min_omega_255]
    IdentificationOptions:
      type: object
      additionalProperties: false
      properties:
        duration: {type: number, exclusiveMinimum: 0, maximum: 120, description: '[s] of excitation, default 20'}
        signal:
          enum: [prbs, steps, chirp]
          description: 'prbs holds levels for random multiples of 0.15 s, steps for 1 s with a stop between, chirp sweeps 0.2 to 3 Hz; default prbs'
        amplitude:
          type: number
          exclusiveMinimum: 0
          maximum: 1
          description: the largest command as a share of the motor map's range above the deadband, default 0.6
        seed: {type: integer, minimum: 0, maximum: 9007199254740992, description: 'of the excitation, default 1'}
    IdentifiedDirection:
      type: object
      additionalProperties: false
      required: [slope, deadband, levels, samples]
      properties:
        slope: {type: number, description: '[counts per rad/s]'}
        deadband: {type: number, description: 'L [counts]'}
        levels: {type: integer, minimum: 0, description: distinct command magnitudes above the deadband}
        samples: {type: integer, minimum: 0, description: speed samples under such a command}
    IdentifiedWheel:
      type: object
      additionalProperties: false
      required: [time_constant, forward, reverse, r2, rmse]
      properties:
        time_constant: {type: number, description: '[s]'}
        forward: {$ref: '#/components/schemas/IdentifiedDirection'}
        reverse: {$ref: '#/components/schemas/IdentifiedDirection'}
        r2: {type: [number, 'null'], description: of the simulated against the measured speed}
        rmse: {type: [number, 'null'], description: '[rad/s]'}
    IdentificationFields:
      description: |
        A fit of the wheels: per wheel and direction the motor map, per wheel the time
        constant, the robot's dead time, the fit's quality and what is missing from the data.
        `plant` and `motor` are blocks any config accepts (as `plant` and
        `constraints.motor`), null when the fit failed.
      type: object
      required: [robot, created, ok, wheels, latency, fit, messages, plant, motor]
      properties:
        robot: {type: [string, 'null']}
        created: {type: integer, description: '[ms since the Unix epoch]'}
        ok: {type: boolean, description: the data sufficed and the fit explains them}
        wheels:
          type: object
          additionalProperties: false
          required: [left, right]
          properties:
            left: {$ref: '#/components/schemas/IdentifiedWheel'}
            right: {$ref: '#/components/schemas/IdentifiedWheel'}
        latency: {type: number, description: '[s] the dead time from a command to the wheels'}
        fit:
          type: object
          additionalProperties: false
          required: [r2, rmse]
          properties:
            r2: {type: [number, 'null']}
            rmse: {type: [number, 'null'], description: '[rad/s]'}
        messages: {type: array, items: {type: string}, description: what to change in the data}
        plant:
          oneOf:
            - $ref: '#/components/schemas/EffectivePlantConfig'
            - type: 'null'
        motor:
          oneOf:
            - $ref: '#/components/schemas/Motor'
            - type: 'null'
        geometry:
          description: |
            From the robot's POSE lines beside its ENC lines (a job's fit only): each wheel's
            radius scale (true / announced radius, also in `plant.wheel_radius_scale`) from the
            distance along the heading, then the effective half-track from the turns; null
            without POSE lines or without enough of both motions.
          oneOf:
            - type: 'null'
            - type: object
              additionalProperties: false
              required: [wheel_radius_scale, half_track, announced_half_track, samples]
              properties:
                wheel_radius_scale:
                  type: array
                  minItems: 2
                  maxItems: 2
                  items: {type: number}
                  description: '[left, right]'
                half_track: {type: number, description: '[m] effective'}
                announced_half_track: {type: number, description: '[m] as HELLO gave it (or the default)'}
                samples: {type: integer, minimum: 0, description: POSE lines paired with an ENC line}
    Identification:
      description: A fit, as the job made it.
      type: object
      unevaluatedProperties: false
      allOf:
        - $ref: '#/components/schemas/IdentificationFields'
    StoredIdentification:
      description: A fit the store holds, with its id.
      type: object
      unevaluatedProperties: false
      allOf:
        - $ref: '#/components/schemas/IdentificationFields'
        - type: object
          required: [id]
          properties:
            id: {type: integer, minimum: 1, description: in the store}
    StoredIdentificationWithMeta:
      description: One identification of the history, with what the store kept beside it.
      type: object
      unevaluatedProperties: false
      allOf:
        - $ref: '#/components/schemas/IdentificationFields'
        - type: object
          required: [id, meta]
          properties:
            id: {type: integer, minimum: 1, description: in the store}
            meta:
              description: the excitation's options and the record's line counts
              type: object
    RunIdentification:
      description: A recorded run's frames fitted.
      type: object
      unevaluatedProperties: false
      allOf:
        - $ref: '#/components/schemas/IdentificationFields'
        - type: object
          required: [run]
          properties:
            run: {type: integer, minimum: 1, description: the run's id}
    IdentificationJob:
      type: object
      additionalProperties: false
      required: [robot, state, progress, started, finished, reason, messages, options, commands, encoder_lines, pose_lines, identification_id, result, series]
      properties:
        robot: {type: string}
        state: {enum: [running, fitting, saving, done, failed]}
        progress: {type: number, minimum: 0, maximum: 1}
        started: {type: integer, description: '[ms since the Unix epoch]'}
        finished: {type: [integer, 'null'], description: '[ms since the Unix epoch]'}
        reason: {type: [string, 'null'], description: why it failed}
        messages: {type: array, items: {type: string}, description: the fit's sufficiency messages}
        options:
          description: the options it runs with, every one
          allOf:
            - $ref: '#/components/schemas/IdentificationOptions'
            - type: object
              required: [duration, signal, amplitude, seed]
        commands: {type: integer, minimum: 0, description: CMD lines sent and recorded}
        encoder_lines: {type: integer, minimum: 0, description: ENC lines recorded (known once fitting)}
        pose_lines: {type: integer, minimum: 0, description: POSE lines recorded (known once fitting)}
        identification_id: {type: [integer, 'null'], description: the stored result's id once done}
        result:
          description: the fit once made (also when its data did not suffice), else null
          oneOf:
            - $ref: '#/components/schemas/Identification'
            - type: 'null'
        series:
          description: the measured and the fitted model's wheel speeds for a plot, once fitted
          oneOf:
            - type: 'null'
            - type: object
              additionalProperties: false
              required: [t, measured, simulated]
              properties:
                t: {type: array, items: {type: number}, description: '[s] on the job''s clock'}
                measured: {$ref: '#/components/schemas/WheelSeries'}
                simulated: {$ref: '#/components/schemas/WheelSeries'}
    WheelSeries:
      type: object
      additionalProperties: false
      required: [left, right]
      properties:
        left: {type: array, items: {type: [number, 'null']}, description: '[rad/s]'}
        right: {type: array, items: {type: [number, 'null']}, description: '[rad/s]'}
    # ---- storage ------------------------------------------------------------------------
    SavedConfig:
      type: object
      additionalProperties: false
      required: [name, updated, config]
      properties:
        name: {type: string, maxLength: 128}
        updated: {type: integer, description: '[ms since the Unix epoch]'}
        config: {$ref: '#/components/schemas/EffectiveConfig'}
    RunFields:
      description: A recorded run.
      type: object
      required: [id, session, robot, mode, plant, state, stop_reason, fault, started, ended, frames, bytes,
        incomplete, incomplete_reason, metrics]
      properties:
        id: {type: integer, minimum: 1}
        mode:
          description: the config's mode
          oneOf:
            - $ref: '#/components/schemas/Mode'
            - type: 'null'
        plant:
          type: [string, 'null']
          description: the plant as the session named it (`ideal`, `constrained`, `realistic`, `robot`)
        session: {type: string, description: the session's id}
        robot: {type: [string, 'null'], description: 'the robot it drove, or null (simulated)'}
        state: {$ref: '#/components/schemas/SessionState'}
        stop_reason:
          description: as a session's; `server_stopped` for a run the server's stop cut short (SIGTERM, or a kill or crash found at the next start)
          enum: [duration, reached, fault, server_stopped, null]
        fault: {type: [string, 'null'], description: 'what faulted the run, when stop_reason is fault'}
        started: {type: integer, description: '[ms since the Unix epoch]'}
        ended: {type: [integer, 'null'], description: '[ms since the Unix epoch]; null while it runs; a run cut by a crash ends at its last batch'}
        frames: {type: integer, minimum: 0, description: frames recorded (on disk) so far}
        bytes: {type: integer, minimum: 0, description: '[B] of frame text the record holds'}
        incomplete: {type: boolean, description: 'frames are missing from the record: a write failed (a full disk) or the recording queue was full; the run itself went on'}
        incomplete_reason: {type: [string, 'null'], description: 'why frames are missing, or null'}
        metrics: {$ref: '#/components/schemas/Metrics'}
    RunSummary:
      type: object
      unevaluatedProperties: false
      allOf:
        - $ref: '#/components/schemas/RunFields'
        - type: object
          required: [summary]
          properties:
            summary:
              type: object
              description: the config as the list gives it - the mode's own reference (`trajectory` or `path`) and, for a path, `path.waypoint_count` instead of `path.waypoints`
    Run:
      description: A recorded run with its config.
      type: object
      unevaluatedProperties: false
      allOf:
        - $ref: '#/components/schemas/RunFields'
        - type: object
          required: [config]
          properties:
            config: {$ref: '#/components/schemas/EffectiveConfig'}
    # ---- scorecards ---------------------------------------------------------------------
    Suite:
      type: object
      description: Scenarios x variants x seeds, each a run of the simulated plant.
      additionalProperties: false
      required: [scenarios]
      properties:
        scenarios:
          type: array
          minItems: 1
          maxItems: 64
          items:
            type: object
            additionalProperties: false
            required: [name, config]
            properties:
              name: {type: string, minLength: 1, description: unique in the suite}
              config: {$ref: '#/components/schemas/Config'}
        variants:
          type: array
          description: 'JSON merge patches of each scenario''s config (default: one, "as given")'
          minItems: 1
          maxItems: 24
          items:
            type: object
            additionalProperties: false
            required: [name]
            properties:
              name: {type: string, minLength: 1, description: unique in the suite}
              patch: {$ref: '#/components/schemas/ConfigPatch'}
        seeds:
          type: array
          description: each sets /plant/seed of a realistic scenario (default [1])
          minItems: 1
          maxItems: 16
          items: {type: integer, minimum: 0, maximum: 9007199254740992}
    ScorecardFigures:
      type: object
      additionalProperties: false
      required: [figures]
      properties:
        figures:
          type: array
          items:
            type: object
            additionalProperties: false
            required: [name, label, unit, higher_is_better, display_scale, decimals, per_run]
            properties:
              name: {type: string, minLength: 1}
              label: {type: string, minLength: 1}
              unit: {type: string, description: 'of the shown value; empty for none'}
              higher_is_better: {type: boolean}
              display_scale: {type: number, exclusiveMinimum: 0}
              decimals: {type: integer, minimum: 0}
              per_run: {type: boolean, description: 'each row carries it (else the summary only)'}
    ScoreFigures:
      description: The figures a scorecard compares.
      type: object
      required: [rms_error, mean_error_after_2s, max_error, final_error, path_deviation_rms, saturated_fraction, effort, smoothness, time_to_finish, compute_us_mean, compute_us_p99]
      properties:
        rms_error: {type: number, minimum: 0, description: '[m]'}
        mean_error_after_2s: {type: number, minimum: 0, description: '[m]'}
        max_error: {type: number, minimum: 0, description: '[m]'}
        final_error: {type: number, minimum: 0, description: '[m]'}
        path_deviation_rms: {type: [number, 'null'], minimum: 0, description: '[m] path mode only'}
        saturated_fraction: {type: number, minimum: 0, maximum: 1}
        effort: {type: number, minimum: 0, description: 'mean of V^2 + omega^2 [m^2/s^2 + rad^2/s^2]'}
        smoothness: {type: number, minimum: 0, description: '[rad/s^2] mean |omega[k] - omega[k-1]| / dt'}
        time_to_finish: {type: [number, 'null'], minimum: 0, description: '[s]'}
        compute_us_mean: {type: number, minimum: 0, description: '[us] the controller''s own time per step'}
        compute_us_p99: {type: number, minimum: 0, description: '[us]'}
    ScoreRow:
      description: One run's figures.
      type: object
      unevaluatedProperties: false
      allOf:
        - $ref: '#/components/schemas/ScoreFigures'
        - type: object
          required: [scenario, variant, seed, weight, waypoints_reached, waypoint_count, stop_reason, steps]
          properties:
            scenario: {type: string}
            variant: {type: string}
            seed: {type: integer, minimum: 0}
            weight:
              type: number
              minimum: 1
              description: |
                The rows of the scenarios x variants x seeds grid this run stands for: a scenario
                whose plant draws nothing at random (no `plant`) runs once, with the first seed,
                for all the seeds.
            waypoints_reached: {type: integer, minimum: 0}
            waypoint_count: {type: integer, minimum: 0}
            stop_reason: {enum: [none, duration, reached, fault]}
            steps: {type: integer, minimum: 0}
    ScoreSummary:
      description: One variant's figures, each the mean over its rows weighted by `weight` and over the rows that have it (time_to_finish over the rows that finished); compute_us_p99 is the 99th percentile over every step of its rows.
      type: object
      unevaluatedProperties: false
      allOf:
        - $ref: '#/components/schemas/ScoreFigures'
        - type: object
          required: [variant, rows, finished, waypoint_share]
          properties:
            variant: {type: string}
            rows: {type: integer, minimum: 0, description: runs}
            finished: {type: integer, minimum: 0, description: runs that reached their goal}
            waypoint_share:
              type: number
              minimum: 0
              maximum: 1
              description: mean of waypoints_reached / waypoint_count over the rows with goals
    BestVariants:
      description: The variant best on each figure (the lowest, the highest waypoint_share), null when none has it.
      type: object
      additionalProperties: false
      required: [rms_error, mean_error_after_2s, max_error, final_error, path_deviation_rms, saturated_fraction, effort, smoothness, time_to_finish, waypoint_share, compute_us_mean, compute_us_p99]
      properties:
        rms_error: {type: [string, 'null']}
        mean_error_after_2s: {type: [string, 'null']}
        max_error: {type: [string, 'null']}
        final_error: {type: [string, 'null']}
        path_deviation_rms: {type: [string, 'null']}
        saturated_fraction: {type: [string, 'null']}
        effort: {type: [string, 'null']}
        smoothness: {type: [string, 'null']}
        time_to_finish: {type: [string, 'null']}
        waypoint_share: {type: [string, 'null']}
        compute_us_mean: {type: [string, 'null']}
        compute_us_p99: {type: [string, 'null']}
    Scorecard:
      type: object
      additionalProperties: false
      required: [rows, summary, best]
      properties:
        rows: {type: array, items: {$ref: '#/components/schemas/ScoreRow'}, description: 'scenario-major, then variant, then seed'}
        summary: {type: array, items: {$ref: '#/components/schemas/ScoreSummary'}, description: one per variant}
        best: {$ref: '#/components/schemas/BestVariants'}
    CompareJob:
      type: object
      additionalProperties: false
      required: [id, state, done, total]
      properties:
        id: {type: string}
        state: {enum: [running, done, cancelled]}
        done: {type: integer, minimum: 0, description: runs finished}
        total: {type: integer, minimum: 0, description: runs in the suite}
        result: {$ref: '#/components/schemas/Scorecard'}
    Tune:
      type: object
      additionalProperties: false
      required: [suite]
      properties:
        suite:
          description: Scenarios and seeds as for `/api/v1/compare`, without variants.
          type: object
        base: {type: object, description: 'the merge patch of the variant tuned and judged against'}
        parameters:
          type: array
          minItems: 1
          maxItems: 32
          items:
            type: object
            additionalProperties: false
            required: [pointer, range]
            properties:
              pointer:
                description: a JSON pointer to a number of the config, or several that take one value
                oneOf:
                  - {type: string}
                  - {type: array, minItems: 1, items: {type: string}}
              range: {type: array, minItems: 2, maxItems: 2, items: {type: number}}
              scale: {enum: [linear, log]}
        objective:
          type: object
          additionalProperties: false
          required: [figures]
          properties:
            figures:
              type: object
              description: summary figure -> weight; the objective is their weighted sum
              additionalProperties: {type: number}
            constraints:
              type: object
              description: summary figure -> its bound, absolute or as a ratio to the base's
              additionalProperties:
                type: object
                additionalProperties: false
                properties:
                  max: {type: number}
                  max_ratio: {type: number, exclusiveMinimum: 0}
        budget:
          type: object
          additionalProperties: false
          properties:
            evaluations: {type: integer, minimum: 1, maximum: 5000}
            seconds: {type: number, exclusiveMinimum: 0, maximum: 900}
        seed: {type: integer, minimum: 0}
        search:
          type: object
          additionalProperties: false
          properties:
            global: {enum: [crs2, esch, direct_l, random, none]}
            local: {enum: [bobyqa, cobyla, none]}
            global_share: {type: number, minimum: 0, maximum: 1}
        validation_seeds: {type: array, minItems: 1, maxItems: 16, items: {type: integer, minimum: 0}}
        robust:
          type: object
          additionalProperties: false
          description: each candidate also on perturbed plants; the worst counts
          properties:
            motor_gain: {type: number, minimum: 0, maximum: 0.5}
            latency_steps: {type: integer, minimum: 0, maximum: 20}
    TuneTraceEntry:
      type: object
      additionalProperties: false
      required: [evaluation, stage, values, objective, score, feasible, best]
      properties:
        evaluation: {type: integer, minimum: 1}
        stage: {enum: [global, local]}
        values: {type: array, items: {type: number}, description: per parameter}
        objective: {type: [number, 'null'], description: null when the config validation refused the candidate}
        score: {type: number, description: the objective with the constraints' penalty}
        feasible: {type: boolean}
        best: {type: number, description: the best score so far}
    TuneScored:
      type: object
      additionalProperties: false
      required: [objective, score, feasible, violation, rows, summary]
      properties:
        objective: {type: [number, 'null']}
        score: {type: number}
        feasible: {type: boolean}
        violation: {type: number, minimum: 0}
        rows: {type: array, items: {type: object}}
        summary: {type: array, items: {type: object}, description: one per plant}
        values: {type: array, items: {type: number}}
        patch: {type: object, description: the merge patch over the base}
        variant_patch: {type: object, description: the base with the patch merged}
    TuneResult:
      type: object
      additionalProperties: false
      required: [parameters, best, base, trace, validation, evaluations, seconds, stopped]
      properties:
        parameters: {type: array, items: {type: object}}
        best: {$ref: '#/components/schemas/TuneScored'}
        base: {$ref: '#/components/schemas/TuneScored'}
        trace: {type: array, items: {$ref: '#/components/schemas/TuneTraceEntry'}}
        validation:
          type: object
          additionalProperties: false
          required: [seeds]
          properties:
            seeds: {type: array, items: {type: integer}}
            best: {$ref: '#/components/schemas/TuneScored'}
            base: {$ref: '#/components/schemas/TuneScored'}
        evaluations: {type: integer, minimum: 0}
        seconds: {type: number, minimum: 0}
        stopped: {enum: [evaluations, seconds, converged, cancelled]}
    TuneJob:
      type: object
      additionalProperties: false
      required: [id, state, done, total, best, trace]
      properties:
        id: {type: string}
        state: {enum: [running, done, cancelled]}
        done: {type: integer, minimum: 0, description: evaluations so far}
        total: {type: integer, minimum: 0, description: the budget's evaluations}
        best: {type: [number, 'null'], description: the best score so far}
        trace: {type: array, items: {$ref: '#/components/schemas/TuneTraceEntry'}}
        result: {$ref: '#/components/schemas/TuneResult'}
    RobotKey:
      type: object
      additionalProperties: false
      required: [robot, key, created, replaced]
      properties:
        robot: {type: string, description: 'the robot id: 1 to 32 of [A-Za-z0-9_.-]'}
        key: {type: string, pattern: '^[0-9a-f]{64}$', description: 'the key in hex, shown this once'}
        created: {type: integer, description: '[ms since the Unix epoch]'}
        replaced: {type: boolean, description: the id had a key before (which no longer works)}
    RobotAuthPolicy:
      type: object
      description: Who the robot bridge admits (--robot-auth, --serial-auth).
      additionalProperties: false
      required: [tcp, serial, refused]
      properties:
        tcp: {enum: [required, 'off'], description: robots dialling in over TCP}
        serial: {enum: [required, 'off'], description: robots on serial links}
        refused: {type: integer, minimum: 0, description: connections refused for their credentials}
    # ---- WebSocket messages -------------------------------------------------------------
    StreamCommand:
      description: What a session stream's client may send.
      oneOf:
        - type: object
          additionalProperties: false
          required: [type]
          properties:
            type: {const: start}
            rate: {$ref: '#/components/schemas/Rate'}
        - type: object
          additionalProperties: false
          required: [type]
          properties:
            type: {enum: [pause, stop, reset]}
    HelloMessage:
      description: First on a session stream, and again after a reset.
      type: object
      additionalProperties: false
      required: [type, session, config, frames]
      properties:
        type: {const: hello}
        session: {$ref: '#/components/schemas/SessionSummary'}
        config: {$ref: '#/components/schemas/EffectiveConfig'}
        frames: {type: array, items: {$ref: '#/components/schemas/Frame'}, description: 'the frames in the session''s memory (its last `--history-window` seconds): the first one''s step is where they start; `GET /api/v1/sessions/{id}/frames` gives those before'}
    FrameMessage:
      description: One control step.
      type: object
      additionalProperties: false
      required: [type, frame]
      properties:
        type: {const: frame}
        frame: {$ref: '#/components/schemas/Frame'}
    StateMessage:
      description: A state change, with the metrics once the run has ended.
      type: object
      unevaluatedProperties: false
      allOf:
        - $ref: '#/components/schemas/SessionStatus'
        - type: object
          required: [type]
          properties:
            type: {const: state}
            metrics: {$ref: '#/components/schemas/Metrics'}
    ConfigMessage:
      description: The config after a PATCH.
      type: object
      additionalProperties: false
      required: [type, config]
      properties:
        type: {const: config}
        config: {$ref: '#/components/schemas/EffectiveConfig'}
    DeletedMessage:
      description: The session was deleted (a session stream closes after it).
      type: object
      additionalProperties: false
      required: [type, id]
      properties:
        type: {const: deleted}
        id: {type: string}
    ErrorMessage:
      description: A client message was refused; the fields of a Problem.
      type: object
      additionalProperties: false
      required: [type, title, status, detail]
      properties:
        type: {const: error}
        title: {type: string}
        status: {type: integer, minimum: 400, maximum: 599}
        detail: {type: string}
        pointer: {type: string}
        errors:
          type: array
          minItems: 1
          items:
            type: object
            additionalProperties: false
            required: [pointer, detail]
            properties:
              pointer: {type: string}
              detail: {type: string}
    FleetMessage:
      description: |
        Every session's summary, on connect and at 5 Hz. Each periodic summary carries its
        tick: the server makes one every 200 ms from its start, tick k at tick 0's time plus
        k * 200 ms, so a client measures a summary's lateness against its own tick's time. A
        client is sent ticks n + 1, n + 2, ... after the message on connect (tick n, the latest
        tick, with the fleet as it is at connect); a gap in the numbers is that many summaries
        dropped for it, oldest first, while it did not read.
      type: object
      additionalProperties: false
      required: [type, tick, tick_time, sessions, estop]
      properties:
        type: {const: fleet}
        tick: {type: integer, minimum: 0, description: "the fleet tick this summary was made at, counted from the server's start (0 before the first)"}
        tick_time: {type: integer, description: "[ms since the Unix epoch] the tick's scheduled time, whole milliseconds: tick 0's time + tick * 200"}
        sessions: {type: array, items: {$ref: '#/components/schemas/SessionSummary'}}
        estop: {type: boolean, description: the software stop latch}
    FleetMapMessage:
      description: |
        The fleet stream's map view (`view=map`) of the periodic summary, on connect and at
        5 Hz: what a map of the fleet, its alerts and its table show of each session, one array
        per field; entry i of every array is session i (oldest first, as in `fleet`). The
        figures are rounded to what a supervisor reads; the full view has them exact. `tick`
        and `tick_time` are those of `fleet`: the two views of one tick carry the same.
      type: object
      additionalProperties: false
      required: [type, tick, tick_time, estop, sessions]
      properties:
        type: {const: fleet_map}
        tick: {type: integer, minimum: 0, description: "the fleet tick, as in `fleet`"}
        tick_time: {type: integer, description: "[ms since the Unix epoch] the tick's scheduled time, as in `fleet`"}
        estop: {type: boolean, description: the software stop latch}
        sessions:
          type: object
          additionalProperties: false
          required: [id, state, mode, plant, robot, step, stop_reason, t, x, y, theta, error,
                     twin_error, saturated_fraction, saturated_recent, link]
          properties:
            id: {type: array, items: {type: string}}
            state: {type: array, items: {$ref: '#/components/schemas/SessionState'}}
            mode: {type: array, items: {$ref: '#/components/schemas/Mode'}}
            plant: {type: array, items: {enum: [ideal, constrained, realistic, robot]}}
            robot: {type: array, items: {type: [string, 'null']}, description: the bound robot's id}
            step: {type: array, items: {type: integer, minimum: 0}, description: frames recorded so far}
            stop_reason: {type: array, items: {$ref: '#/components/schemas/StopReason'}}
            t: {type: array, items: {type: [number, 'null']}, description: "[s] the latest frame's time to 1 ms; null before the first step"}
            x: {type: array, items: {type: [number, 'null']}, description: "[m] the latest frame's x to 0.1 mm; null before the first step"}
            y: {type: array, items: {type: [number, 'null']}, description: "[m] the latest frame's y to 0.1 mm; null before the first step"}
            theta: {type: array, items: {type: [number, 'null']}, description: "[rad] the latest frame's theta to 1e-4; null before the first step"}
            error: {type: array, items: {type: [number, 'null'], minimum: 0}, description: "[m] the latest frame's error to 0.1 mm; null before the first step"}
            twin_error: {type: array, items: {type: [number, 'null'], minimum: 0}, description: "[m] the latest frame's twin_error to 0.1 mm; null before the first step or without a twin"}
            saturated_fraction: {type: array, items: {type: number, minimum: 0, maximum: 1}, description: "the summary's saturated_fraction to 1e-4"}
            saturated_recent: {type: array, items: {type: number, minimum: 0, maximum: 1}, description: "the summary's saturated_recent to 1e-4"}
            link:
              type: array
              description: "the summary's link, its command latency to 0.01 ms and its line rate to 0.1 lines/s; null for a simulated session"
              items:
                oneOf:
                  - $ref: '#/components/schemas/LinkFigures'
                  - type: 'null'
    CreatedMessage:
      type: object
      additionalProperties: false
      required: [type, session]
      properties:
        type: {const: created}
        session: {$ref: '#/components/schemas/SessionSummary'}
    EstopMessage:
      description: The software stop latch changed.
      type: object
      additionalProperties: false
      required: [type, engaged]
      properties:
        type: {const: estop}
        engaged: {type: boolean}
    RobotConnectedEvent:
      type: object
      additionalProperties: false
      required: [type, event, robot, transport, authenticated]
      properties:
        type: {const: event}
        event: {const: robot_connected}
        robot: {type: string}
        transport: {enum: [tcp, serial]}
        authenticated: {type: boolean, description: the link proved the robot's key}
    RobotDisconnectedEvent:
      type: object
      additionalProperties: false
      required: [type, event, robot]
      properties:
        type: {const: event}
        event: {const: robot_disconnected}
        robot: {type: string}
    CalibrationEvent:
      description: A calibration job's status, about twice a second while it runs and when it ends.
      type: object
      additionalProperties: false
      required: [type, event, robot, job]
      properties:
        type: {const: event}
        event: {const: calibration}
        robot: {type: string}
        job: {$ref: '#/components/schemas/CalibrationJob'}
    IdentificationEvent:
      description: An identification job's status (without its result and series), about twice a second while it runs and when it ends.
      type: object
      additionalProperties: false
      required: [type, event, robot, job]
      properties:
        type: {const: event}
        event: {const: identification}
        robot: {type: string}
        job:
          type: object
          description: an IdentificationJob without `result` and `series`
    SerialUnavailableEvent:
      description: A serial device could not be opened (once, until it opens again).
      type: object
      additionalProperties: false
      required: [type, event, device, reason]
      properties:
        type: {const: event}
        event: {const: serial_unavailable}
        device: {type: string}
        reason: {type: string}
    SessionStreamMessage:
      description: What the server sends on a session stream.
      oneOf:
        - $ref: '#/components/schemas/HelloMessage'
        - $ref: '#/components/schemas/FrameMessage'
        - $ref: '#/components/schemas/StateMessage'
        - $ref: '#/components/schemas/ConfigMessage'
        - $ref: '#/components/schemas/DeletedMessage'
        - $ref: '#/components/schemas/ErrorMessage'
    FleetStreamMessage:
      description: What the server sends on the fleet stream.
      oneOf:
        - $ref: '#/components/schemas/FleetMessage'
        - $ref: '#/components/schemas/FleetMapMessage'
        - $ref: '#/components/schemas/StateMessage'
        - $ref: '#/components/schemas/CreatedMessage'
        - $ref: '#/components/schemas/DeletedMessage'
        - $ref: '#/components/schemas/EstopMessage'
        - $ref: '#/components/schemas/RobotConnectedEvent'
        - $ref: '#/components/schemas/RobotDisconnectedEvent'
        - $ref: '#/components/schemas/CalibrationEvent'
        - $ref: '#/components/schemas/IdentificationEvent'
        - $ref: '#/components/schemas/SerialUnavailableEvent'
