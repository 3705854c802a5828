openapi: 3.0.3
info:
  title: antcov serve
  version: 0.1.0
  description: |
    The HTTP/JSON API of `antcov serve WORLD`: a coverage run that goes on until stopped,
    streamed live to Foxglove over its WebSocket (the port printed at start) and steered
    here. Every error is `{"error": "..."}` naming the field and its valid range, with a
    4xx status for a bad request; the server keeps running after any request.

    Access: the server binds to 127.0.0.1 unless `--bind` says otherwise, and any other
    address needs an access token (`--token-file FILE` or `ANTCOV_TOKEN`, at least 16
    printable characters). With a token set, every request but `GET /health`,
    `GET /status` and the page's files (`GET /`, `/page.js`, `/page.css`) must carry
    `Authorization: Bearer TOKEN` (401 otherwise). Watching the
    WebSocket's topics and reading its parameters need no token; its control paths
    (services, setting parameters, publishing on `/antcov/commands`) work for a client
    only after it has called the `/antcov/authenticate` service with `{"token": "..."}`.

    The WebSocket's services take the bodies of the routes here and answer what they
    answer, or fail with the same error: `/antcov/pause`, `/antcov/resume`,
    `/antcov/step` (`POST /step`), `/antcov/set_rate` (`POST /speed`),
    `/antcov/commands` (`POST /commands`), `/antcov/snapshot`
    (`GET /snapshot/state.json`), `/antcov/reset` (`POST /reset`).

    Limits: bodies up to 64 KiB (413 beyond), request heads up to 16 KiB and 64 headers
    (431 beyond), at most 100 commands per request, at most 64 requests queued for the
    simulation thread (503 beyond, counted in `busy_refusals`), at most 256 connections
    (503 beyond), two snapshots built at once (503 beyond), at most 1000 faults scheduled
    through the API waiting for their trigger (422 beyond). A connection that sends no
    complete head within 10 s (also between requests) is closed; a body not sent within
    10 s gets 408. An unknown path gets 404 and a method a path does not take 405. Every
    one of these answers is a JSON `{"error": "..."}` too; the one exception is a request
    the HTTP parser cannot read at all (no valid request line, a malformed header or
    Content-Length), which it answers with a bare 400 and closes.

    Memory stays flat however long the run and however many commands it takes: the
    newest 10 000 events (`GET /events`) and the newest 10 000 commands
    (`GET /snapshot/state.json`) are kept, with counts of those dropped; a recording
    keeps every command on disk, so each of its files replays on its own.
servers:
  - url: http://127.0.0.1:8080
paths:
  /:
    get:
      summary: The page a browser shows of the run (always open; it holds nothing of the run).
      description: |
        One HTML page with its script (`/page.js`) and style (`/page.css`), compiled into
        the binary, under a Content-Security-Policy that allows only these files and this
        API. It reads `GET /status` every 500 ms and `GET /snapshot/view.png` every 2 s
        (one request of each at a time, none while the page is hidden) and has controls
        for pause, resume, step, the rate, a kidnap or erase fault and adding or removing
        a robot, showing each answer or refusal as the API gives it. With a token set it
        asks for the token and sends it as `Authorization: Bearer`; never in a URL.
      responses:
        "200":
          description: The page.
          content:
            text/html: {}
  /health:
    get:
      summary: Liveness, for supervisors (always open).
      responses:
        "200":
          description: The server runs.
          content:
            application/json:
              schema:
                type: object
                required: [ok, time, steps]
                properties:
                  ok: {type: boolean}
                  time: {type: number, description: simulated seconds}
                  steps: {type: integer}
  /status:
    get:
      summary: The run now (always open; refreshed every 0.1 s and after each request).
      responses:
        "200":
          description: The status.
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Status"}
  /events:
    get:
      summary: The run's events from number `since` on, a page at a time.
      description: |
        Events are numbered from 0 in the order they happened. The last 10 000 are kept;
        `dropped` says how many of those asked for are gone. Ask for `next` to go on.
      security: [{token: []}]
      parameters:
        - {name: since, in: query, schema: {type: integer, minimum: 0, default: 0}}
        - {name: limit, in: query, schema: {type: integer, minimum: 1, maximum: 1000, default: 100}}
      responses:
        "200":
          description: A page.
          content:
            application/json:
              schema:
                type: object
                required: [first, next, dropped, events]
                properties:
                  first: {type: integer}
                  next: {type: integer}
                  dropped: {type: integer}
                  events:
                    type: array
                    items: {$ref: "#/components/schemas/Event"}
        "400": {$ref: "#/components/responses/Bad"}
        "401": {$ref: "#/components/responses/Unauthorized"}
  /commands:
    post:
      summary: Apply commands now, in order (the library's `Command` values).
      description: |
        One command object or an array of 1 to 100. Each is checked with the world file's
        ranges before anything changes (a `drive`: `heading` -π to π radians, `speed` 0 to
        1e6 m/s; a `schedule_fault` while 1000 scheduled ones wait is refused); the first refused one stops the list (those
        before it stay applied and are listed). Every applied command is an event and is
        recorded, so the recording replays it.
      security: [{token: []}]
      requestBody:
        required: true
        content:
          application/json:
            schema:
              oneOf:
                - {$ref: "#/components/schemas/Command"}
                - type: array
                  minItems: 1
                  maxItems: 100
                  items: {$ref: "#/components/schemas/Command"}
            examples:
              kidnap: {value: {command: inject_fault, fault: {kind: kidnap, robot: 0, distance: 0.5}}}
              erase: {value: {command: inject_fault, fault: {kind: erase, count: 5, width: 0.5, height: 0.5}}}
              add: {value: {command: add_robot}}
              remove: {value: {command: remove_robot, robot: 3}}
              speed_factor: {value: {command: set_speed_factor, factor: 0.5}}
              controller: {value: {command: set_controller, robot: 1, controller: no-trails}}
      responses:
        "200":
          description: All applied.
          content:
            application/json:
              schema:
                type: object
                required: [applied]
                properties:
                  applied: {type: array, items: {$ref: "#/components/schemas/Applied"}}
        "400": {$ref: "#/components/responses/Bad"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "413":
          description: The body is over 64 KiB.
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Error"}
        "422":
          description: A command was refused (out of range, no such robot, no free pose, too many scheduled faults waiting).
          content:
            application/json:
              schema:
                type: object
                required: [error, index, applied]
                properties:
                  error: {type: string}
                  index: {type: integer}
                  applied: {type: array, items: {$ref: "#/components/schemas/Applied"}}
        "503": {$ref: "#/components/responses/Busy"}
  /pause:
    post:
      summary: Pause the run.
      security: [{token: []}]
      responses:
        "200": {$ref: "#/components/responses/Status"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "503": {$ref: "#/components/responses/Busy"}
  /resume:
    post:
      summary: Resume at the rate asked for.
      security: [{token: []}]
      responses:
        "200": {$ref: "#/components/responses/Status"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "503": {$ref: "#/components/responses/Busy"}
  /step:
    post:
      summary: Take physics steps while paused; answers when they are taken.
      security: [{token: []}]
      requestBody:
        required: false
        content:
          application/json:
            schema:
              type: object
              required: [steps]
              additionalProperties: false
              properties:
                steps: {type: integer, minimum: 1, maximum: 100000, description: "default 1 (empty body)"}
      responses:
        "200": {$ref: "#/components/responses/Status"}
        "400": {$ref: "#/components/responses/Bad"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "409": {description: The run is not paused.}
        "503": {$ref: "#/components/responses/Busy"}
  /speed:
    post:
      summary: Set the simulation rate (not the robots' speed factor).
      security: [{token: []}]
      requestBody:
        required: true
        content:
          application/json:
            schema:
              type: object
              required: [rate]
              additionalProperties: false
              properties:
                rate: {$ref: "#/components/schemas/Rate"}
      responses:
        "200": {$ref: "#/components/responses/Status"}
        "400": {$ref: "#/components/responses/Bad"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "503": {$ref: "#/components/responses/Busy"}
  /reset:
    post:
      summary: Start a new run in place of this one; the recording goes on in a new file.
      description: |
        `{}` (or no body) runs the same scenario and seed again, `seed` another seed,
        `scenario` another scenario (as `GET /snapshot/state.json` shows one). The
        recording's next file is named after the new seed and numbered on from the last;
        it replays on its own. Steps waiting in `POST /step` are answered 409.
      security: [{token: []}]
      requestBody:
        content:
          application/json:
            schema:
              type: object
              additionalProperties: false
              properties:
                seed: {type: integer, minimum: 0}
                scenario: {type: object}
      responses:
        "200": {$ref: "#/components/responses/Status"}
        "400": {$ref: "#/components/responses/Bad"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "422":
          description: The scenario cannot run here (too large for the memory budget, or its first recording file exists).
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Error"}
        "503": {$ref: "#/components/responses/Busy"}
  /snapshot/trail.png:
    get:
      summary: The trail raster as a grayscale PNG, north up, at most 1024 pixels a side.
      security: [{token: []}]
      responses:
        "200":
          description: The picture.
          content:
            image/png: {}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "503": {$ref: "#/components/responses/Busy"}
  /snapshot/view.png:
    get:
      summary: The page's picture, RGB, north up, at most 512 pixels a side.
      description: |
        Patches outside the coverage grey, those of the coverage in progress white until
        visited and green after, the trail darkening them to blue, the walls red. The
        simulation thread copies the data (the trail blocks written since the last
        picture only); drawing and encoding happen on another thread. It counts as a
        snapshot (two at once, 503 beyond).
      security: [{token: []}]
      responses:
        "200":
          description: The picture.
          headers:
            x-antcov-extent:
              description: "the world rectangle shown, metres: `x0 y0 x1 y1` (lower left, upper right)"
              schema: {type: string}
          content:
            image/png: {}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "503": {$ref: "#/components/responses/Busy"}
  /snapshot/state.json:
    get:
      summary: The scenario, the newest commands with their steps, and the status.
      description: |
        With `commands_dropped` 0 this rebuilds the run up to now (the scenario and every
        command at its step). Only the newest 10 000 commands are kept
        (`commands_kept_max`); the recording, when there is one, holds them all.
      security: [{token: []}]
      responses:
        "200":
          description: The state.
          content:
            application/json:
              schema:
                type: object
                required: [antcov, scenario, commands, commands_total, commands_dropped, commands_kept_max, status]
                properties:
                  antcov: {type: string}
                  commands_total: {type: integer, description: commands applied in all}
                  commands_dropped: {type: integer, description: "the oldest commands, no longer kept (commands_total - len(commands))"}
                  commands_kept_max: {type: integer, description: "commands kept at most: 10000"}
                  scenario: {type: object, description: "the Scenario (schema 1), as antcov sim --json embeds it"}
                  commands:
                    type: array
                    items:
                      type: array
                      minItems: 2
                      maxItems: 2
                      items: {}
                      description: "[step, Command]"
                  status: {$ref: "#/components/schemas/Status"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "503": {$ref: "#/components/responses/Busy"}
components:
  securitySchemes:
    token: {type: http, scheme: bearer}
  responses:
    Status:
      description: The status after the request.
      content:
        application/json:
          schema: {$ref: "#/components/schemas/Status"}
    Bad:
      description: Malformed or out of range; the error names the field and the valid range.
      content:
        application/json:
          schema: {$ref: "#/components/schemas/Error"}
    Unauthorized:
      description: A token is set and the request does not carry it.
      content:
        application/json:
          schema: {$ref: "#/components/schemas/Error"}
    Busy:
      description: The simulation thread has too many requests queued, two snapshots are being built, the server has 256 connections open, or it is stopping.
      content:
        application/json:
          schema: {$ref: "#/components/schemas/Error"}
  schemas:
    Error:
      type: object
      required: [error]
      properties:
        error: {type: string}
    Rate:
      description: A multiple of real time (0.001 to 100000) or "max" (as fast as possible).
      oneOf:
        - {type: number, minimum: 0.001, maximum: 100000}
        - {type: string, enum: [max]}
    Command:
      type: object
      required: [command]
      description: |
        `ant_sim::command::Command` as JSON, tagged by `command`: `inject_fault` and
        `schedule_fault` ({fault}), `add_robot` ({at?: {x, y, heading}}), `remove_robot`
        ({robot}), `set_speed_factor` ({factor: 0 to 10}), `set_controller`
        ({robot?, controller, params?}), `fill_trails` ({darkness: 0 to 1}). A fault is
        tagged by `kind` (kidnap, erase, faint_pen, fail, sensor_noise) with the
        world file's fields and ranges.
      properties:
        command:
          type: string
          enum: [inject_fault, schedule_fault, add_robot, remove_robot, set_speed_factor, set_controller, fill_trails]
    Applied:
      type: object
      required: [step, command, result]
      properties:
        step: {type: integer}
        command: {$ref: "#/components/schemas/Command"}
        result: {type: string, enum: [done, robot_added, scheduled, applied, skipped]}
        robot: {type: integer, description: the new robot's id (robot_added)}
    Event:
      type: object
      required: [step, time, kind]
      description: An `ant_sim::sim::Event` (fields beyond these depend on `kind`).
      properties:
        step: {type: integer}
        time: {type: number}
        kind: {type: string}
    Status:
      type: object
      required: [time, steps, paused, rate, sim_speed, speed_factor, coverages, cover_times,
                 covered_fraction, robots, stuck_events, events, clients, busy_refusals, wall_seconds]
      properties:
        time: {type: number, description: simulated seconds}
        steps: {type: integer}
        paused: {type: boolean}
        rate: {$ref: "#/components/schemas/Rate"}
        sim_speed: {type: number, description: simulated seconds per wall second over the last second}
        speed_factor: {type: number}
        coverages: {type: integer, description: coverages completed}
        cover_times: {type: array, items: {type: number}}
        covered_fraction: {type: number}
        robots:
          type: array
          items:
            type: object
            required: [id, x, y, heading_deg, failed, stuck]
            properties:
              id: {type: integer}
              x: {type: number}
              y: {type: number}
              heading_deg: {type: number}
              failed: {type: boolean}
              stuck: {type: boolean}
        stuck_events: {type: integer}
        events: {type: integer}
        clients: {type: integer, description: Foxglove WebSocket clients connected}
        busy_refusals: {type: integer}
        recording:
          nullable: true
          type: object
          required: [file, bytes, finished]
          properties:
            file: {type: string}
            bytes: {type: integer}
            finished: {type: array, items: {type: string}}
        wall_seconds: {type: number}
        live_rates:
          type: object
          description: most messages per wall-clock second live clients get of each topic (`--live-rate`)
          properties:
            tf: {type: number}
            readings: {type: number}
            scene: {type: number}
            grids: {type: number}
            fraction: {type: number}
            time: {type: number}
        live_sent:
          type: object
          description: |
            messages sent to live clients so far, per topic (each once, however many
            clients take it); `grids_unchanged` counts grids not sent because they had not
            changed
          properties:
            tf: {type: integer}
            readings: {type: integer}
            scene: {type: integer}
            trail: {type: integer}
            coverage: {type: integer}
            fraction: {type: integer}
            events: {type: integer}
            grids_unchanged: {type: integer}
