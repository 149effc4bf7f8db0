openapi: 3.1.0
info:
  title: ddrive
  version: 0.1.0
  summary: LQR tracking sessions for differential-drive robots, over REST and WebSocket.
  description: |
    One process runs many tracking sessions (a tracker, its config, a plant and its recorded
    frames) and serves them to the dashboard, scripts and supervisors.

    **Authentication.** Every route but `/healthz` and the static files needs the server's token
    as `Authorization: Bearer TOKEN`. WebSocket upgrades may give it as the `token` query
    parameter instead (browsers cannot set headers on upgrades). The dashboard is opened at
    `http://HOST:PORT/?token=TOKEN`, the URL the server prints when it starts.

    **Host and Origin.** The Host header must name the bind address (or `localhost` for a
    loopback bind) or a configured host name, else 421. A WebSocket upgrade whose Origin names
    another host gets 403. No CORS headers unless origins are configured.

    **Errors.** Every 4xx and 5xx body is `application/problem+json` (RFC 9457), see
    `components/schemas/Problem`; `pointer` names the offending field by JSON pointer into the
    request body (e.g. `/lqr/q`). Bad input changes nothing.

    **Units.** SI throughout: m, s, rad, m/s, rad/s; wheel commands in counts (-255..255).

    **Frames.** One object per control step, the same field names in REST, WebSocket and CSV
    (see `components/schemas/Frame`). Every frame carries its `step` index, so a client that sees
    a gap (a slow reader's queue drops the oldest frames) can fill it from
    `GET /api/v1/sessions/{id}/frames?from=A&to=B`.

    **Session states.** `created` → `running` ⇄ `paused` → `finished` | `stopped` | `faulted`;
    `reset` returns any state to `created` (frames cleared). Rates: `1`, `2`, `10` (times real
    time) or `"max"` (as fast as possible).
  x-websocket-envelopes:
    description: |
      WebSocket messages are JSON text frames, each an object with a `type`.

      Session stream, `GET /api/v1/sessions/{id}/stream?token=TOKEN` (server → client):
        - `{"type":"hello","session":SessionSummary,"config":Config,"frames":[Frame,...]}`
          first, with every frame recorded so far (a late joiner can draw the whole run). A
          hello may come again (after a reset): it replaces everything the client holds.
        - `{"type":"frame","frame":Frame}` once per control step, in step order.
        - `{"type":"state","id":ID,"state":STATE,"rate":RATE,"step":N,"stop_reason":REASON|null}`
          on every state change; with `"metrics":Metrics` once the run has ended.
        - `{"type":"config","config":Config}` after a PATCH of the config.
        - `{"type":"deleted","id":ID}` before the server closes the stream of a deleted session.
        - `{"type":"error","status":N,"title":"...","detail":"...","pointer":"..."}` in reply to
          a client message that was refused (same fields as a Problem).
      Session stream (client → server): `{"type":"start","rate":1|2|10|"max"}` (rate optional,
      default 1), `{"type":"pause"}`, `{"type":"stop"}`, `{"type":"reset"}`.

      Fleet stream, `GET /api/v1/stream?token=TOKEN` (server → client):
        - `{"type":"fleet","sessions":[SessionSummary,...],"estop":BOOL}` on connect and then at
          5 Hz.
        - `{"type":"state","id":ID,"state":STATE,"rate":RATE,"step":N,"stop_reason":REASON|null}`
          on every session's state change.
        - `{"type":"created","session":SessionSummary}` and `{"type":"deleted","id":ID}`.
        - `{"type":"estop","engaged":BOOL}` when the software stop latch changes.
        - `{"type":"event","event":NAME,...}` other fleet events. Robots send
          `robot_connected` (with `robot`, `transport` and `authenticated`) and
          `robot_disconnected` (with `robot`), `calibration` (with `robot`
          and `job`, the job's status, about twice a second and when it ends) and
          `serial_unavailable` (with `device` and `reason`).

      Limits: a client message above 64 KiB closes the stream with code 1009; the server pings
      an idle stream; a reader whose queue stays full for 5 s is disconnected; on shutdown the
      server closes every stream with code 1001 (going away).
servers:
  - url: http://127.0.0.1:8080
security:
  - bearer: []
paths:
  /healthz:
    get:
      summary: Liveness probe (no token needed).
      security: []
      responses:
        '200':
          description: The server is up.
          content:
            application/json:
              schema:
                type: object
                properties:
                  status: {const: ok}
                  sessions: {type: integer}
  /metrics:
    get:
      summary: Prometheus text metrics.
      description: |
        `ddrive_sessions{state}`, `ddrive_steps_total`, `ddrive_steps_per_second`,
        `ddrive_websocket_clients`, `ddrive_frames_dropped_total`, `ddrive_http_connections`,
        `ddrive_http_requests_total{route,code}`, `ddrive_http_request_duration_seconds{route}`
        (histogram), `ddrive_robot_auth_refused_total{reason}` (robot connections refused for
        their credentials: `no_answer`, `no_key`, `wrong_answer`, `rate_limited`),
        `ddrive_robot_connections_refused_total` (for an id already connected).
      responses:
        '200':
          description: Metrics in the Prometheus text exposition format 0.0.4.
          content:
            text/plain: {}
        '401': {$ref: '#/components/responses/Problem'}
  /api/v1/openapi.yaml:
    get:
      summary: This document.
      responses:
        '200':
          description: OpenAPI 3.1 description.
          content:
            application/yaml: {}
  /api/v1/sessions:
    get:
      summary: Every session's summary.
      responses:
        '200':
          description: The sessions, oldest first.
          content:
            application/json:
              schema:
                type: object
                properties:
                  sessions:
                    type: array
                    items: {$ref: '#/components/schemas/SessionSummary'}
    post:
      summary: Create a session from a config.
      description: The body is a Config; absent fields take their defaults. The session starts
        in state `created`.
      requestBody:
        required: true
        content:
          application/json:
            schema: {$ref: '#/components/schemas/Config'}
      responses:
        '201':
          description: Created; `Location` is `/api/v1/sessions/{id}`.
          headers:
            Location: {schema: {type: string}}
          content:
            application/json:
              schema: {$ref: '#/components/schemas/Session'}
        '400': {$ref: '#/components/responses/Problem'}
        '413': {$ref: '#/components/responses/Problem'}
        '422': {$ref: '#/components/responses/Problem'}
        '429': {$ref: '#/components/responses/Problem'}
  /api/v1/sessions/{id}:
    parameters:
      - $ref: '#/components/parameters/id'
    get:
      summary: Config, state, latest frame and metrics.
      responses:
        '200':
          description: The session.
          content:
            application/json:
              schema: {$ref: '#/components/schemas/Session'}
        '404': {$ref: '#/components/responses/Problem'}
    patch:
      summary: Change the config (JSON merge patch, RFC 7396).
      description: |
        While `created`, any field. While `paused`, only `lqr`, `constraints` and `tolerance`
        (retuning mid-run; the new values apply from the next step, the recorded frames stay);
        another field gives 409 naming it. Other states: 409.
      requestBody:
        required: true
        content:
          application/merge-patch+json:
            schema: {type: object}
          application/json:
            schema: {type: object}
      responses:
        '200':
          description: The session with its new config.
          content:
            application/json:
              schema: {$ref: '#/components/schemas/Session'}
        '404': {$ref: '#/components/responses/Problem'}
        '409': {$ref: '#/components/responses/Problem'}
        '422': {$ref: '#/components/responses/Problem'}
    delete:
      summary: Stop and delete the session; its streams get a `deleted` message and close.
      responses:
        '204': {description: Deleted.}
        '404': {$ref: '#/components/responses/Problem'}
  /api/v1/sessions/{id}/start:
    parameters:
      - $ref: '#/components/parameters/id'
    post:
      summary: Start (from created) or resume (from paused), at a rate.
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
        '404': {$ref: '#/components/responses/Problem'}
        '409': {$ref: '#/components/responses/Problem'}
        '422': {$ref: '#/components/responses/Problem'}
  /api/v1/sessions/{id}/pause:
    parameters:
      - $ref: '#/components/parameters/id'
    post:
      summary: Pause a running session.
      responses:
        '200':
          description: The session summary after the change.
          content:
            application/json:
              schema: {$ref: '#/components/schemas/SessionSummary'}
        '404': {$ref: '#/components/responses/Problem'}
        '409': {$ref: '#/components/responses/Problem'}
  /api/v1/sessions/{id}/stop:
    parameters:
      - $ref: '#/components/parameters/id'
    post:
      summary: Stop a created, running or paused session for good (state `stopped`).
      responses:
        '200':
          description: The session summary after the change.
          content:
            application/json:
              schema: {$ref: '#/components/schemas/SessionSummary'}
        '404': {$ref: '#/components/responses/Problem'}
        '409': {$ref: '#/components/responses/Problem'}
  /api/v1/sessions/{id}/reset:
    parameters:
      - $ref: '#/components/parameters/id'
    post:
      summary: Back to `created` with no frames, from any state.
      responses:
        '200':
          description: The session summary after the change.
          content:
            application/json:
              schema: {$ref: '#/components/schemas/SessionSummary'}
        '404': {$ref: '#/components/responses/Problem'}
  /api/v1/sessions/{id}/bind:
    parameters:
      - $ref: '#/components/parameters/id'
    post:
      summary: Bind the session to a robot (or back to the simulated plant with null).
      description: Only while `created`. An unknown robot gives 422 at `/robot`.
      requestBody:
        required: true
        content:
          application/json:
            schema:
              type: object
              additionalProperties: false
              required: [robot]
              properties:
                robot: {type: [string, 'null']}
      responses:
        '200':
          description: The session summary after the change.
          content:
            application/json:
              schema: {$ref: '#/components/schemas/SessionSummary'}
        '404': {$ref: '#/components/responses/Problem'}
        '409': {$ref: '#/components/responses/Problem'}
        '422': {$ref: '#/components/responses/Problem'}
  /api/v1/sessions/{id}/frames:
    parameters:
      - $ref: '#/components/parameters/id'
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
      summary: Recorded frames as JSON, or CSV for `Accept text/csv`.
      responses:
        '200':
          description: The frames with from <= step < to.
          content:
            application/json:
              schema:
                type: object
                properties:
                  id: {type: string}
                  frames:
                    type: array
                    items: {$ref: '#/components/schemas/Frame'}
            text/csv:
              schema:
                type: string
                description: A header line with the frame's field names (the gain as columns
                  k11 k12 k13 k21 k22 k23), then one line per frame.
        '404': {$ref: '#/components/responses/Problem'}
        '422': {$ref: '#/components/responses/Problem'}
  /api/v1/sessions/{id}/stream:
    parameters:
      - $ref: '#/components/parameters/id'
      - $ref: '#/components/parameters/token'
    get:
      summary: WebSocket stream of one session (see x-websocket-envelopes).
      responses:
        '101': {description: Switching protocols.}
        '403': {$ref: '#/components/responses/Problem'}
        '404': {$ref: '#/components/responses/Problem'}
        '426': {$ref: '#/components/responses/Problem'}
  /api/v1/stream:
    parameters:
      - $ref: '#/components/parameters/token'
    get:
      summary: WebSocket fleet stream (see x-websocket-envelopes).
      responses:
        '101': {description: Switching protocols.}
        '403': {$ref: '#/components/responses/Problem'}
        '426': {$ref: '#/components/responses/Problem'}
  /api/v1/simulate:
    post:
      summary: Stateless batch run of a config.
      description: |
        Returns every frame and the run's metrics (the summary fields of `ddrive-sim`).
        `?frames=false` returns the metrics only. Runs with more steps than the server's
        batch limit (duration / dt) give 422 at `/duration`.
      parameters:
        - name: frames
          in: query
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
                properties:
                  frames:
                    type: array
                    items: {$ref: '#/components/schemas/Frame'}
                  metrics: {$ref: '#/components/schemas/Metrics'}
        '400': {$ref: '#/components/responses/Problem'}
        '422': {$ref: '#/components/responses/Problem'}
  /api/v1/gain:
    post:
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
                v: {type: number, description: 'V_d [m/s], may be negative'}
                theta: {type: number, default: 0, description: 'theta_d [rad] in [-pi, pi]'}
                dt: {type: number, default: 0.05, description: 'Ts [s] in [0.001, 1]'}
                q: {$ref: '#/components/schemas/Weight'}
                r: {$ref: '#/components/schemas/Weight'}
      responses:
        '200':
          description: The solution.
          content:
            application/json:
              schema:
                type: object
                properties:
                  K: {type: array, description: '2x3, as its two rows; u = -K e'}
                  P: {type: array, description: 3x3}
                  eigenvalues:
                    type: array
                    description: of A - B K, as [re, im] pairs
                    items: {type: array, items: {type: number}}
                  spectral_radius: {type: number}
                  converged: {type: boolean}
                  iterations: {type: integer}
                  residual: {type: number}
        '422': {$ref: '#/components/responses/Problem'}
  /api/v1/compare:
    post:
      summary: Run a scorecard suite and answer its table.
      description: |
        Every scenario x variant x seed of the suite runs on the simulated plant (a variant's
        patch merged into the scenario's config by RFC 7396, a seed set at `/plant/seed` of a
        realistic scenario), off the I/O threads. A bad suite gives 422 naming the field inside
        the suite (`/variants/1/patch/lqr/q`); more than 64 scenarios, 16 variants, 16 seeds or
        10^6 control steps in all give 413 naming the limit. For a progress bar, use
        `/api/v1/compare/jobs`.
      requestBody:
        required: true
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/Suite'
      responses:
        '200':
          description: One row per run, one summary per variant, and the best variant per figure.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Scorecard'
        '400':
          $ref: '#/components/responses/Problem'
        '413':
          $ref: '#/components/responses/Problem'
        '422':
          $ref: '#/components/responses/Problem'
  /api/v1/compare/jobs:
    post:
      summary: Start a scorecard suite in the background.
      description: The suite is checked first (422/413 as for `/api/v1/compare`); at most two run at once (429).
      requestBody:
        required: true
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/Suite'
      responses:
        '202':
          description: Started; poll the job at its Location.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/CompareJob'
        '413':
          $ref: '#/components/responses/Problem'
        '422':
          $ref: '#/components/responses/Problem'
        '429':
          $ref: '#/components/responses/Problem'
  /api/v1/compare/jobs/{id}:
    parameters:
      - $ref: '#/components/parameters/id'
    get:
      summary: A scorecard job's progress, and its result once done.
      responses:
        '200':
          description: The job.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/CompareJob'
        '404':
          $ref: '#/components/responses/Problem'
    delete:
      summary: Cancel a scorecard job (before its next run) and forget it.
      responses:
        '204':
          description: Cancelled.
        '404':
          $ref: '#/components/responses/Problem'
  /api/v1/suites/standard:
    get:
      summary: The standard scorecard suite.
      description: |
        The report's six scenarios on the ideal and the constrained plant, the lab robot as it
        really is on the figure-8, the sine path and the forward-backward curve, a straight
        line with a motor gain error; the report's LQR and the controller options as variants;
        seeds 1, 2, 3. `ddrive-sim compare` runs it when given no suite.
      responses:
        '200':
          description: The suite.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Suite'
  /api/v1/curves:
    get:
      summary: The curve library for trajectory references.
      responses:
        '200':
          description: Curves in display order.
          content:
            application/json:
              schema:
                type: object
                properties:
                  curves:
                    type: array
                    items:
                      type: object
                      properties:
                        name: {type: string, description: the config's `curve` value}
                        description: {type: string}
  /api/v1/presets:
    get:
      summary: The report's scenarios as ready-to-load configs.
      responses:
        '200':
          description: Presets.
          content:
            application/json:
              schema:
                type: object
                properties:
                  presets:
                    type: array
                    items:
                      type: object
                      properties:
                        name: {type: string}
                        title: {type: string}
                        description: {type: string}
                        config: {$ref: '#/components/schemas/Config'}
  /api/v1/estop:
    get:
      summary: The software stop latch.
      responses:
        '200':
          description: Latch state.
          content:
            application/json:
              schema:
                type: object
                properties:
                  engaged: {type: boolean}
    post:
      summary: Engage (stops every running or paused session; starts give 409) or release.
      description: A software stop, not an emergency stop. Engaging also sends 0 0 to every
        robot and ends every calibration; while engaged, sessions and calibrations do not start.
        Releasing it starts nothing.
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
                properties:
                  engaged: {type: boolean}
                  stopped: {type: integer, description: sessions stopped by this call}
        '422': {$ref: '#/components/responses/Problem'}
  /api/v1/robots:
    get:
      summary: Every robot the bridge knows, connected or not (restored from the data directory).
      responses:
        '200':
          description: The fleet.
          content:
            application/json:
              schema:
                type: object
                properties:
                  robots: {type: array, items: {$ref: '#/components/schemas/Robot'}}
                  estop: {type: boolean, description: the software stop latch}
                  refused: {type: integer, description: connections refused for a duplicate id}
                  auth: {$ref: '#/components/schemas/RobotAuthPolicy'}
  /api/v1/robots/{id}:
    parameters:
      - $ref: '#/components/parameters/id'
    get:
      summary: One robot.
      responses:
        '200':
          description: The robot.
          content:
            application/json:
              schema: {$ref: '#/components/schemas/Robot'}
        '404': {$ref: '#/components/responses/Problem'}
    delete:
      summary: Forget a robot that is neither connected nor driven, with its calibrations.
      responses:
        '204': {description: Forgotten.}
        '404': {$ref: '#/components/responses/Problem'}
        '409': {$ref: '#/components/responses/Problem'}
  /api/v1/robots/{id}/calibration:
    parameters:
      - $ref: '#/components/parameters/id'
    post:
      summary: Start a calibration job (bisection for L, a least-squares fit of the slope).
      description: The robot must be connected and not driven (409 otherwise, and while the
        software stop is engaged). Both wheels turn forwards then backwards for about half a
        minute with the default options. The result is stored before the job reports done,
        and used by the robot's sessions from then on; a failed job leaves the previous
        calibration in place.
      requestBody:
        required: false
        content:
          application/json:
            schema: {$ref: '#/components/schemas/CalibrationOptions'}
      responses:
        '202':
          description: Started; Location names the job.
          content:
            application/json:
              schema: {$ref: '#/components/schemas/CalibrationJob'}
        '404': {$ref: '#/components/responses/Problem'}
        '409': {$ref: '#/components/responses/Problem'}
        '422': {$ref: '#/components/responses/Problem'}
    get:
      summary: The calibration in use.
      responses:
        '200':
          description: Per wheel and direction.
          content:
            application/json:
              schema: {$ref: '#/components/schemas/Calibration'}
        '404': {$ref: '#/components/responses/Problem'}
    put:
      summary: Set a calibration by hand (stored with synchronous=FULL before the 200).
      requestBody:
        required: true
        content:
          application/json:
            schema: {$ref: '#/components/schemas/Calibration'}
      responses:
        '200':
          description: Stored and in use.
          content:
            application/json:
              schema: {$ref: '#/components/schemas/Calibration'}
        '404': {$ref: '#/components/responses/Problem'}
        '409': {$ref: '#/components/responses/Problem'}
        '422': {$ref: '#/components/responses/Problem'}
  /api/v1/robots/{id}/calibration/job:
    parameters:
      - $ref: '#/components/parameters/id'
    get:
      summary: The progress of the robot's calibration job, or how it ended.
      responses:
        '200':
          description: The job.
          content:
            application/json:
              schema: {$ref: '#/components/schemas/CalibrationJob'}
        '404': {$ref: '#/components/responses/Problem'}
    delete:
      summary: Abort the job (the robot gets 0 0; the previous calibration stays).
      responses:
        '200':
          description: The job after the abort.
          content:
            application/json:
              schema: {$ref: '#/components/schemas/CalibrationJob'}
        '404': {$ref: '#/components/responses/Problem'}
  /api/v1/robots/{id}/calibrations:
    parameters:
      - $ref: '#/components/parameters/id'
    get:
      summary: The robot's calibration history, newest first.
      responses:
        '200':
          description: The history.
          content:
            application/json:
              schema:
                type: object
                properties:
                  calibrations: {type: array, items: {$ref: '#/components/schemas/Calibration'}}
        '404': {$ref: '#/components/responses/Problem'}
        '503': {$ref: '#/components/responses/Problem'}
  /api/v1/robots/{id}/key:
    parameters:
      - $ref: '#/components/parameters/id'
    post:
      summary: Enroll a robot, known or not yet, with a fresh key (returned this once).
      description: |
        Creates 256 random bits for the id and returns them as hex, once: the key is kept in the
        server's database (owner-only file) and never returned or logged again. The robot
        answers each connection's `CHALLENGE <nonce>` with
        `HELLO <id> <ticks> [<r> <b>] AUTH <hmac>`, hmac = HMAC-SHA256(key, nonce + " " + id)
        in lower-case hex (`api/robot-protocol.md`). Posting again replaces the key. A robot
        connected without this key (with none, or with the key it replaces) is sent `0 0` and
        dropped; its session faults. The key is committed before the response.
      responses:
        '201':
          description: Enrolled.
          headers:
            Cache-Control: {schema: {const: no-store}}
          content:
            application/json:
              schema: {$ref: '#/components/schemas/RobotKey'}
        '200':
          description: 'The key is replaced: the previous one no longer works.'
          headers:
            Cache-Control: {schema: {const: no-store}}
          content:
            application/json:
              schema: {$ref: '#/components/schemas/RobotKey'}
        '401': {$ref: '#/components/responses/Problem'}
        '405': {$ref: '#/components/responses/Problem'}
        '422': {$ref: '#/components/responses/Problem'}
        '503': {$ref: '#/components/responses/Problem'}
    delete:
      summary: Revoke the robot's key.
      description: |
        The robot connected with it is sent `0 0` and dropped (its session faults), and it is
        refused from the next connection on. Committed before the response.
      responses:
        '204': {description: Revoked.}
        '401': {$ref: '#/components/responses/Problem'}
        '404': {$ref: '#/components/responses/Problem'}
        '405': {$ref: '#/components/responses/Problem'}
        '422': {$ref: '#/components/responses/Problem'}
        '503': {$ref: '#/components/responses/Problem'}
  /api/v1/configs:
    get:
      summary: The saved configurations.
      responses:
        '200':
          description: By name.
          content:
            application/json:
              schema:
                type: object
                properties:
                  configs: {type: array, items: {$ref: '#/components/schemas/SavedConfig'}}
  /api/v1/configs/{name}:
    parameters:
      - name: name
        in: path
        required: true
        schema: {type: string, maxLength: 128}
    get:
      summary: One saved configuration.
      responses:
        '200':
          description: The configuration.
          content:
            application/json:
              schema: {$ref: '#/components/schemas/SavedConfig'}
        '404': {$ref: '#/components/responses/Problem'}
    put:
      summary: Save a configuration under a name (validated as for a session).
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
        '422': {$ref: '#/components/responses/Problem'}
    delete:
      summary: Delete a saved configuration.
      responses:
        '204': {description: Deleted.}
        '404': {$ref: '#/components/responses/Problem'}
  /api/v1/runs:
    get:
      summary: The recorded runs (every session that ended), newest first.
      description: The server keeps the newest `--max-runs` runs (1000 by default) with their
        frames; recording a run deletes the oldest beyond that.
      responses:
        '200':
          description: The runs.
          content:
            application/json:
              schema:
                type: object
                properties:
                  runs: {type: array, items: {$ref: '#/components/schemas/Run'}}
  /api/v1/runs/{id}:
    parameters:
      - $ref: '#/components/parameters/id'
    get:
      summary: One run with its config.
      responses:
        '200':
          description: The run.
          content:
            application/json:
              schema: {$ref: '#/components/schemas/Run'}
        '404': {$ref: '#/components/responses/Problem'}
  /api/v1/runs/{id}/frames:
    parameters:
      - $ref: '#/components/parameters/id'
    get:
      summary: The run's frames.
      responses:
        '200':
          description: Every frame, in step order.
          content:
            application/json:
              schema:
                type: object
                properties:
                  frames: {type: array, items: {$ref: '#/components/schemas/Frame'}}
        '404': {$ref: '#/components/responses/Problem'}
components:
  securitySchemes:
    bearer:
      type: http
      scheme: bearer
  parameters:
    id:
      name: id
      in: path
      required: true
      schema: {type: string}
    token:
      name: token
      in: query
      required: false
      description: The server's token, for WebSocket upgrades from browsers.
      schema: {type: string}
  responses:
    Problem:
      description: An RFC 9457 problem.
      content:
        application/problem+json:
          schema: {$ref: '#/components/schemas/Problem'}
  schemas:
    Problem:
      type: object
      properties:
        type: {type: string, description: '"about:blank"'}
        title: {type: string, description: the status's reason phrase}
        status: {type: integer}
        detail: {type: string, description: what is wrong, for a human}
        pointer: {type: string, description: JSON pointer of the offending field, when one is}
        errors:
          type: array
          description: the same as pointer and detail, in RFC 9457's example form
          items:
            type: object
            properties:
              pointer: {type: string}
              detail: {type: string}
    Rate:
      description: Times real time, or as fast as possible.
      oneOf:
        - enum: [1, 2, 10]
        - const: max
    State:
      enum: [created, running, paused, finished, stopped, faulted]
    Weight:
      description: A diagonal (3 or 2 numbers) or a full symmetric matrix (rows).
      oneOf:
        - type: array
          items: {type: number}
        - type: array
          items: {type: array, items: {type: number}}
    Curve:
      type: object
      additionalProperties: false
      properties:
        curve: {type: string, description: a name from GET /api/v1/curves}
        amplitude: {type: number, description: '[m]'}
        frequency: {type: number, description: '[1/s], multiplies t'}
    Config:
      type: object
      additionalProperties: false
      description: The run configuration shared with ddrive-sim. Unknown fields, wrong types,
        non-finite numbers and out-of-range values give 422 naming the field.
      properties:
        mode: {enum: [trajectory, path]}
        dt: {type: number, minimum: 0.001, maximum: 1, description: 'Ts [s]'}
        duration: {type: number, exclusiveMinimum: 0, maximum: 3600, description: '[s]'}
        robot:
          type: object
          additionalProperties: false
          properties:
            wheel_radius: {type: number, description: '[m]'}
            half_track: {type: number, description: '[m]'}
        initial_pose:
          type: object
          additionalProperties: false
          properties:
            x: {type: number}
            y: {type: number}
            theta: {type: number, minimum: -3.141592653589793, maximum: 3.141592653589793}
        lqr:
          type: object
          additionalProperties: false
          properties:
            q: {$ref: '#/components/schemas/Weight'}
            r: {$ref: '#/components/schemas/Weight'}
        trajectory:
          type: object
          additionalProperties: false
          properties:
            x: {$ref: '#/components/schemas/Curve'}
            y: {$ref: '#/components/schemas/Curve'}
            point_speed: {type: number, description: '[m/s]'}
        path:
          type: object
          additionalProperties: false
          properties:
            waypoints:
              type: array
              maxItems: 10000
              items: {type: array, minItems: 2, maxItems: 2, items: {type: number}}
            speed: {type: number, description: '[m/s]'}
        tolerance: {type: number, minimum: 0, description: '[m]'}
        constraints:
          type: object
          additionalProperties: false
          properties:
            enabled: {type: boolean}
            motor:
              type: object
              description: '{"slope","deadband"} for all wheels, or per wheel and direction'
        plant:
          $ref: '#/components/schemas/PlantConfig'
    Frame:
      type: object
      description: One control step. CSV uses the same names, the gain as k11..k23.
      properties:
        step: {type: integer}
        t: {type: number, description: '[s]'}
        x: {type: number, description: '[m]'}
        y: {type: number, description: '[m]'}
        theta: {type: number, description: '[rad]'}
        x_ref: {type: number}
        y_ref: {type: number}
        theta_ref: {type: number}
        error: {type: number, description: '[m] to the reference or current waypoint'}
        v: {type: number, description: '[m/s] commanded'}
        omega: {type: number, description: '[rad/s] commanded'}
        omega_left: {type: number}
        omega_right: {type: number}
        cmd_left: {type: integer, description: '[counts] -255..255'}
        cmd_right: {type: integer}
        saturated: {type: boolean}
        waypoint: {type: integer, description: -1 for trajectories}
        k: {type: array, description: 'the step''s gain, [[k11,k12,k13],[k21,k22,k23]]'}
        spectral_radius: {type: number}
        measured_left: {type: number, description: '[rad/s] wheel speed that moved the robot into this pose: the simulated plant''s, or the robot''s encoders'}
        measured_right: {type: number, description: '[rad/s]'}
        x_true:
          type: number
          description: "[m] where the robot truly was (realistic plant only; x, y, theta are then the measured pose the controller used)"
        y_true:
          type: number
          description: "[m] (realistic plant only)"
        theta_true:
          type: number
          description: "[rad] (realistic plant only)"
    Metrics:
      type: object
      description: The summary of ddrive-sim.
      properties:
        steps: {type: integer}
        mean_error: {type: number}
        rms_error:
          type: number
          description: "[m] RMS of the frames' error"
        max_error: {type: number}
        mean_error_after_2s: {type: number}
        final_error: {type: number}
        saturated_fraction: {type: number}
        effort:
          type: number
          description: "[SI] mean of v^2 + omega^2 over the commanded steps"
        smoothness:
          type: number
          description: "[rad/s^2] mean of |omega[k] - omega[k-1]| / dt"
        path_deviation_rms:
          type: [number, 'null']
          description: "[m] path mode: RMS distance from the robot to the polyline of the waypoints; null for trajectories"
        waypoints_reached: {type: integer}
        time_to_finish: {type: [number, 'null']}
        stop_reason: {type: string}
    SessionSummary:
      type: object
      properties:
        id: {type: string}
        state: {$ref: '#/components/schemas/State'}
        rate: {$ref: '#/components/schemas/Rate'}
        mode: {enum: [trajectory, path]}
        plant: {enum: [ideal, constrained, robot]}
        robot: {type: [string, 'null'], description: the bound robot's id}
        step: {type: integer, description: frames recorded so far}
        total_steps: {type: integer}
        stop_reason: {type: [string, 'null']}
        frame: {description: the latest frame, or null}
    Session:
      allOf:
        - $ref: '#/components/schemas/SessionSummary'
        - type: object
          properties:
            config: {$ref: '#/components/schemas/Config'}
            frame: {description: the latest frame, or null}
            metrics: {$ref: '#/components/schemas/Metrics'}
    Robot:
      type: object
      properties:
        id: {type: string}
        transport: {enum: [tcp, serial]}
        connected: {type: boolean}
        peer: {type: [string, 'null'], description: address:port or device}
        last_seen: {type: integer, description: '[ms since the Unix epoch]'}
        ticks_per_rev: {type: integer}
        geometry:
          type: object
          properties:
            wheel_radius: {type: number, description: '[m]'}
            half_track: {type: number, description: '[m]'}
            announced: {type: boolean, description: given in HELLO (else the defaults)}
        link:
          type: object
          properties:
            line_rate: {type: number, description: '[lines/s] received'}
            lines: {type: integer}
            malformed: {type: integer, description: malformed, overlong or binary lines dropped}
            commands: {type: integer, description: CMD lines sent}
            dropped: {type: integer, description: lines not sent (write queue full)}
            command_latency_ms: {type: [number, 'null'], description: CMD sent -> ENC applied, mean}
            max_command_latency_ms: {type: number}
        calibration:
          oneOf:
            - {$ref: '#/components/schemas/Calibration'}
            - {type: 'null'}
        driver: {type: [string, 'null'], description: '"session" or "calibration"'}
        session: {type: [string, 'null'], description: the id of the session bound to the robot}
        pose:
          type: object
          properties:
            x: {type: number}
            y: {type: number}
            theta: {type: number}
        wheel_speeds:
          type: object
          description: measured by the encoders [rad/s]
          properties:
            left: {type: number}
            right: {type: number}
        has_key: {type: boolean, description: 'enrolled: POST /api/v1/robots/{id}/key gave it a key'}
        authenticated: {type: boolean, description: 'connected over a link that proved the key'}
    MotorCalibration:
      type: object
      required: [slope, deadband]
      properties:
        omega_255: {type: number, description: '[rad/s] at command 255'}
        deadband: {type: number, description: 'L [counts], the largest command that stalls'}
        slope: {type: number, description: '[counts per rad/s]'}
        intercept: {type: number, description: '[counts], of the fit'}
        residual: {type: number, description: '[rad/s], RMS of the fit'}
        samples: {type: integer}
    WheelCalibration:
      type: object
      required: [forward, reverse]
      properties:
        forward: {$ref: '#/components/schemas/MotorCalibration'}
        reverse: {$ref: '#/components/schemas/MotorCalibration'}
    Calibration:
      type: object
      required: [left, right]
      properties:
        left: {$ref: '#/components/schemas/WheelCalibration'}
        right: {$ref: '#/components/schemas/WheelCalibration'}
        robot: {type: string}
        id: {type: integer}
        created: {type: integer, description: '[ms since the Unix epoch]'}
        age_s: {type: number}
    CalibrationOptions:
      type: object
      additionalProperties: false
      properties:
        settle_time: {type: number, minimum: 0.05, maximum: 10, description: '[s] default 0.4'}
        measure_time: {type: number, minimum: 0.1, maximum: 10, description: '[s] default 0.6'}
        fit_points: {type: integer, minimum: 2, maximum: 64, description: default 8}
        stall_speed: {type: number, description: '[rad/s] below this a wheel stalls, default 0.12'}
        min_omega_255: {type: number, description: '[rad/s] slower at 255 never moves, default 0.5'}
    CalibrationJob:
      type: object
      properties:
        robot: {type: string}
        state: {enum: [running, saving, done, failed]}
        progress: {type: number, minimum: 0, maximum: 1}
        phase: {type: string}
        measurements: {type: integer}
        started: {type: integer}
        finished: {type: [integer, 'null']}
        reason: {type: [string, 'null'], description: why it failed}
        calibration_id: {type: [integer, 'null']}
        options: {$ref: '#/components/schemas/CalibrationOptions'}
    SavedConfig:
      type: object
      properties:
        name: {type: string}
        updated: {type: integer, description: '[ms since the Unix epoch]'}
        config: {$ref: '#/components/schemas/Config'}
    Run:
      type: object
      properties:
        id: {type: integer}
        session: {type: string}
        robot: {type: [string, 'null']}
        state: {$ref: '#/components/schemas/State'}
        started: {type: integer}
        ended: {type: [integer, 'null']}
        frames: {type: integer}
        metrics: {$ref: '#/components/schemas/Metrics'}
        config: {$ref: '#/components/schemas/Config'}
    PlantConfig:
      type: object
      additionalProperties: false
      description: |
        The robot as it really is. Absent: the report's ideal plant, or its constrained one
        when constraints are enabled. Present: each wheel follows its commanded speed (through
        the motor map under constraints) times its motor gain, `latency` later, through a
        first-order lag; the true pose moves with the true wheel radii; the controller sees
        odometry from the quantized encoders with the nominal geometry, or an external sensor.
        Left and right pairs are [left, right].
      properties:
        motor_lag:
          type: number
          minimum: 0
          maximum: 1
          description: "[s] first-order time constant of each wheel's speed; 0 = none"
        latency:
          type: number
          minimum: 0
          maximum: 1
          description: "[s] from a command leaving the controller to the wheels; 0 = none"
        encoder_ticks:
          type: integer
          minimum: 0
          maximum: 1000000
          description: "[ticks per wheel revolution]; 0 = exact angles"
        motor_gain:
          type: array
          minItems: 2
          maxItems: 2
          items:
            type: number
            minimum: 0
            maximum: 2
          description: actual / mapped wheel speed, left and right (a calibration error)
        wheel_radius_scale:
          type: array
          minItems: 2
          maxItems: 2
          items:
            type: number
            exclusiveMinimum: 0
            maximum: 2
          description: true radius / the controller's radius, left and right
        wheel_speed_noise:
          type: number
          minimum: 0
          maximum: 100
          description: "[rad/s] standard deviation, white, per wheel per step"
        pose_source:
          enum: [odometry, external]
          description: odometry (integrated from the encoders, like the robot bridge) or external (a motion-capture-like sensor of the true pose)
        pose_noise:
          type: array
          minItems: 2
          maxItems: 2
          items:
            type: number
            minimum: 0
          description: "[m, rad] standard deviation of the external sensor"
        seed:
          type: integer
          minimum: 0
          maximum: 9007199254740992
          description: every random draw comes from this seed
    Suite:
      type: object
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
              name:
                type: string
                minLength: 1
              config:
                $ref: '#/components/schemas/Config'
        variants:
          type: array
          minItems: 1
          maxItems: 16
          description: JSON merge patches of each scenario's config (default one empty patch)
          items:
            type: object
            additionalProperties: false
            required: [name]
            properties:
              name:
                type: string
                minLength: 1
              patch:
                type: object
        seeds:
          type: array
          minItems: 1
          maxItems: 16
          description: each overrides /plant/seed of a realistic scenario (default [1])
          items:
            type: integer
            minimum: 0
    ScoreFigures:
      type: object
      description: The figures a scorecard compares, SI units.
      properties:
        rms_error:
          type: number
          description: "[m]"
        mean_error_after_2s:
          type: number
          description: "[m]"
        max_error:
          type: number
          description: "[m]"
        final_error:
          type: number
          description: "[m]"
        path_deviation_rms:
          type: [number, 'null']
          description: "[m] path mode only"
        saturated_fraction:
          type: number
        effort:
          type: number
          description: "[SI] mean of v^2 + omega^2"
        smoothness:
          type: number
          description: "[rad/s^2] mean of |delta omega| / dt"
        time_to_finish:
          type: [number, 'null']
          description: "[s]"
        compute_us_mean:
          type: number
          description: "[us] the controller's own time per step"
        compute_us_p99:
          type: number
          description: "[us]"
    Scorecard:
      type: object
      properties:
        rows:
          type: array
          items:
            allOf:
              - $ref: '#/components/schemas/ScoreFigures'
              - type: object
                properties:
                  scenario:
                    type: string
                  variant:
                    type: string
                  seed:
                    type: integer
                  waypoints_reached:
                    type: integer
                  waypoint_count:
                    type: integer
                  stop_reason:
                    type: string
                  steps:
                    type: integer
        summary:
          type: array
          description: one per variant, each figure the mean over its rows (time_to_finish over the rows that finished)
          items:
            allOf:
              - $ref: '#/components/schemas/ScoreFigures'
              - type: object
                properties:
                  variant:
                    type: string
                  rows:
                    type: integer
                  finished:
                    type: integer
                  waypoint_share:
                    type: number
                    description: mean of waypoints_reached / waypoint_count over the rows with goals
        best:
          type: object
          description: the variant best on each figure (lowest, or highest waypoint_share)
          additionalProperties:
            type: [string, 'null']
    CompareJob:
      type: object
      properties:
        id:
          type: string
        state:
          enum: [running, done, cancelled]
        done:
          type: integer
          description: runs finished
        total:
          type: integer
          description: runs in the suite
        result:
          $ref: '#/components/schemas/Scorecard'
    RobotKey:
      type: object
      required: [robot, key, created, replaced]
      properties:
        robot: {type: string, description: 'the robot id: 1 to 32 of [A-Za-z0-9_.-]'}
        key: {type: string, pattern: '^[0-9a-f]{64}$', description: 'the key, in hex: shown this once'}
        created: {type: integer, description: '[ms since the Unix epoch]'}
        replaced: {type: boolean, description: 'the id had a key before, which no longer works'}
    RobotAuthPolicy:
      type: object
      description: Who the robot bridge admits (--robot-auth, --serial-auth).
      properties:
        tcp: {enum: [required, 'off'], description: 'robots dialling in over TCP'}
        serial: {enum: [required, 'off'], description: 'robots on serial links'}
        refused: {type: integer, description: 'connections refused for their credentials'}
