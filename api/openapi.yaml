openapi: 3.1.0
info:
  title: graspd REST API
  version: 0.1.0
  description: |
    Live grasp sessions (Namiki & Ishikawa 1996 sensor-feedback grasping at 1 kHz). Every error is
    `{"error": {"code", "message"}}`. With a token configured (`--token` or GRASPD_TOKEN), POST and
    DELETE need `Authorization: Bearer <token>`; GETs are read-only and open. Mutating requests that
    carry an Origin header must come from an allowed origin. Bodies are limited to 65536 bytes.
    Commands are the same JSON as on the WebSocket (see asyncapi.yaml).
servers:
  - url: http://127.0.0.1:8080/api/v1
security: [{}]  # GETs are open; POST and DELETE name the bearer token themselves
paths:
  /health:
    get:
      operationId: health
      summary: Server health
      responses:
        '200': {description: The server is up., content: {application/json: {schema: {$ref: '#/components/schemas/Health'}}}}
  /ready:
    get:
      operationId: ready
      summary: Readiness for a new session
      description: Readiness for a load balancer (Kubernetes readinessProbe) - 503 while a new physical session would be refused (full).
      responses:
        '200': {description: A new session fits., content: {application/json: {schema: {type: object, properties: {ready: {type: boolean}, sessions: {type: integer}}}}}}
        '503': {description: Full; the body says why., content: {application/json: {schema: {$ref: '#/components/schemas/Error'}}}}
  /scenarios:
    get:
      operationId: listScenarios
      summary: List the scenarios
      responses:
        '200': {description: The scenarios., content: {application/json: {schema: {$ref: '#/components/schemas/ScenarioList'}}}}
  /params:
    get:
      operationId: listParams
      summary: List the parameters
      responses:
        '200': {description: 'Every parameter with its default, unit and range.', content: {application/json: {schema: {$ref: '#/components/schemas/ParamList'}}}}
  /meshes/objects/{name}:
    get:
      operationId: getObjectMesh
      summary: An object's mesh file
      description: The source mesh file of a mesh object (hello's objects[].mesh_url).
      parameters:
        - {name: name, in: path, required: true, schema: {type: string, pattern: '^[A-Za-z0-9_.-]{1,128}$'}}
      responses:
        '200': {description: 'The file, typed by its format (model/obj, model/stl, model/gltf+json, application/octet-stream for PLY).', content: {model/obj: {}, model/stl: {}, model/gltf+json: {}, application/octet-stream: {}}}
        '404': {$ref: '#/components/responses/Error'}
  /meshes/links/{link}/{visual}:
    get:
      operationId: getLinkMesh
      summary: A robot link's mesh file
      description: The mesh file of a URDF mesh visual (hello's links[].visuals[].mesh_url).
      parameters:
        - {name: link, in: path, required: true, schema: {type: integer, minimum: 0}}
        - {name: visual, in: path, required: true, schema: {type: integer, minimum: 0}}
      responses:
        '200': {description: 'The file, typed by its format.', content: {model/obj: {}, model/stl: {}, model/gltf+json: {}, application/octet-stream: {}}}
        '404': {$ref: '#/components/responses/Error'}
  /schema/commands:
    get:
      operationId: commandSchemas
      summary: The JSON Schema of every command
      description: The JSON Schema of every command, generated from the command structs (engine/loop/commands.hpp); asyncapi.yaml's Command lists the same (a test checks it).
      responses:
        '200': {description: One object schema per op., content: {application/json: {schema: {type: object, required: [commands], properties: {commands: {type: array, items: {type: object}}}}}}}
  /sessions:
    get:
      operationId: listSessions
      summary: List the sessions
      responses:
        '200': {description: The sessions., content: {application/json: {schema: {$ref: '#/components/schemas/SessionList'}}}}
    post:
      operationId: createSession
      summary: Create a session
      security: [{bearer: []}, {}]
      requestBody:
        content: {application/json: {schema: {$ref: '#/components/schemas/CreateSession'}}}
      responses:
        '201': {description: Created and running., content: {application/json: {schema: {$ref: '#/components/schemas/SessionCreated'}}}}
        '400': {$ref: '#/components/responses/Error'}
        '401': {$ref: '#/components/responses/Error'}
        '403': {$ref: '#/components/responses/Error'}
        '413': {$ref: '#/components/responses/Error'}
        '503': {description: 'Refused by admission control (code capacity): the message says why.', content: {application/json: {schema: {$ref: '#/components/schemas/Error'}}}}
  /sessions/{id}:
    parameters: [{$ref: '#/components/parameters/SessionId'}]
    get:
      operationId: inspectSession
      summary: Inspect a session
      responses:
        '200': {description: A full state snapshot., content: {application/json: {schema: {$ref: '#/components/schemas/SessionDetail'}}}}
        '400': {$ref: '#/components/responses/Error'}
        '404': {$ref: '#/components/responses/Error'}
    delete:
      operationId: deleteSession
      summary: Delete a session
      security: [{bearer: []}, {}]
      responses:
        '200': {description: Deleted; its WebSocket clients are closed., content: {application/json: {schema: {$ref: '#/components/schemas/Deleted'}}}}
        '400': {$ref: '#/components/responses/Error'}
        '401': {$ref: '#/components/responses/Error'}
        '404': {$ref: '#/components/responses/Error'}
  /sessions/{id}/commands:
    parameters: [{$ref: '#/components/parameters/SessionId'}]
    post:
      operationId: sendCommand
      summary: Send a command
      security: [{bearer: []}, {}]
      requestBody:
        description: One command, the same JSON as on the WebSocket (asyncapi.yaml, components.schemas.Command).
        content: {application/json: {schema: {type: object, required: [op], properties: {op: {type: string}}}}}
      responses:
        '202': {description: Accepted into the session's mailbox., content: {application/json: {schema: {$ref: '#/components/schemas/Ack'}}}}
        '400': {$ref: '#/components/responses/Error'}
        '401': {$ref: '#/components/responses/Error'}
        '404': {$ref: '#/components/responses/Error'}
        '409': {description: 'Refused by the session''s driver (code refused): on a hardware driver pause, step, time_scale, move_object, drag and disturb; estop and recover without physics.', content: {application/json: {schema: {$ref: '#/components/schemas/Error'}}}}
        '503': {description: 'The mailbox is full (code busy).', content: {application/json: {schema: {$ref: '#/components/schemas/Error'}}}}
  /sessions/{id}/telemetry:
    parameters:
      - {$ref: '#/components/parameters/SessionId'}
      - {name: format, in: query, schema: {type: string, enum: [csv, json], default: csv}}
      - {name: from, in: query, description: first time (s), schema: {type: number}}
      - {name: to, in: query, description: last time (s), schema: {type: number}}
    get:
      operationId: exportTelemetry
      summary: Export the recording window
      description: >-
        The session's 1 kHz recording window (default the last 60 s), same columns as `graspd run --csv`,
        streamed in chunks (Transfer-Encoding: chunked) a block of rows at a time: the rows of the window when
        the request arrived. At most 2 exports run at once (503 with Retry-After beyond). No token is needed:
        the rows are the telemetry any watcher of the session's WebSocket gets without one, and the cap bounds
        what exports cost.
      responses:
        '200':
          description: The rows.
          content:
            text/csv: {schema: {type: string}}
            application/json: {schema: {$ref: '#/components/schemas/TelemetryExport'}}
        '400': {$ref: '#/components/responses/Error'}
        '404': {$ref: '#/components/responses/Error'}
        '503': {description: 'Two exports are running (code busy); retry after Retry-After seconds.', content: {application/json: {schema: {$ref: '#/components/schemas/Error'}}}}
  /sessions/{id}/recordings:
    parameters: [{$ref: '#/components/parameters/SessionId'}]
    get:
      operationId: listSessionRecordings
      summary: List a session's recordings
      description: 'The on-disk MCAP recordings of the session (serve --data-dir; docs/recordings.md).'
      responses:
        '200': {description: The recordings., content: {application/json: {schema: {$ref: '#/components/schemas/RecordingList'}}}}
        '404': {description: 'The server keeps no recordings (code no_recordings: start it with --data-dir).', content: {application/json: {schema: {$ref: '#/components/schemas/Error'}}}}
  /recordings:
    get:
      operationId: listRecordings
      summary: List the recordings
      description: 'Every MCAP recording of the data folder (serve --data-dir DIR), live ones included.'
      responses:
        '200': {description: The recordings., content: {application/json: {schema: {$ref: '#/components/schemas/RecordingList'}}}}
        '404': {description: 'The server keeps no recordings (code no_recordings).', content: {application/json: {schema: {$ref: '#/components/schemas/Error'}}}}
  /recordings/{name}:
    parameters:
      - {name: name, in: path, required: true, schema: {type: string, pattern: '^[A-Za-z0-9_-][A-Za-z0-9_.-]{0,122}\.mcap$'}}
    get:
      operationId: downloadRecording
      summary: Download a recording
      description: >-
        The MCAP file (channels /graspd/state, /graspd/events, /graspd/params, /graspd/scene,
        /graspd/safety; the URDF and meshes as attachments). A live recording is readable up to its
        last flushed chunk (at most 0.5 s old); a finished one has its summary and index.
      responses:
        '200': {description: The file., content: {application/x-mcap: {schema: {type: string, format: binary}}}}
        '400': {$ref: '#/components/responses/Error'}
        '404': {$ref: '#/components/responses/Error'}
    delete:
      operationId: deleteRecording
      summary: Delete a recording
      security: [{bearer: []}, {}]
      responses:
        '200': {description: Deleted., content: {application/json: {schema: {type: object, required: [deleted], properties: {deleted: {type: string}}}}}}
        '400': {$ref: '#/components/responses/Error'}
        '401': {$ref: '#/components/responses/Error'}
        '404': {$ref: '#/components/responses/Error'}
        '409': {description: 'Still being written (code live): delete its session first.', content: {application/json: {schema: {$ref: '#/components/schemas/Error'}}}}
  /openapi.yaml:
    get:
      operationId: getOpenApi
      summary: This specification
      responses:
        '200': {description: The OpenAPI document the server implements., content: {application/yaml: {schema: {type: string}}}}
  /asyncapi.yaml:
    get:
      operationId: getAsyncApi
      summary: The WebSocket specification
      description: 'The AsyncAPI document of the graspd.v1 WebSocket. The same endpoint speaks the Foxglove WebSocket protocol to a client that offers the subprotocol foxglove.websocket.v1 (docs/recordings.md).'
      responses:
        '200': {description: The AsyncAPI document., content: {application/yaml: {schema: {type: string}}}}
components:
  securitySchemes:
    bearer: {type: http, scheme: bearer}
  parameters:
    SessionId: {name: id, in: path, required: true, schema: {type: string, pattern: '^([A-Za-z0-9-]{1,63}-)?s[0-9]{1,12}$'}}
  responses:
    Error:
      description: An error.
      content: {application/json: {schema: {$ref: '#/components/schemas/Error'}}}
  schemas:
    RecordingList:
      type: object
      required: [data_dir, recordings]
      properties:
        data_dir: {type: string}
        recordings:
          type: array
          items:
            type: object
            required: [name, session, bytes, age_s, live, url]
            properties:
              name: {type: string, description: '<session>-<UTC time>.mcap'}
              session: {type: string}
              bytes: {type: integer, minimum: 0}
              age_s: {type: number, description: seconds since its last write}
              live: {type: boolean, description: still being written}
              url: {type: string}
    Num: {type: [number, 'null'], description: a number; null where the value is not finite}
    Vec3: {type: array, items: {$ref: '#/components/schemas/Num'}, minItems: 3, maxItems: 3}
    Pose:
      type: object
      additionalProperties: false
      required: [p, q]
      properties:
        p: {$ref: '#/components/schemas/Vec3', description: position (m)}
        q: {type: array, items: {$ref: '#/components/schemas/Num'}, minItems: 4, maxItems: 4, description: 'unit quaternion w, x, y, z'}
    Error:
      type: object
      required: [error]
      properties:
        error:
          type: object
          additionalProperties: false
          required: [code, message]
          properties:
            code:
              type: string
              enum: [bad_request, malformed_json, unknown_op, unknown_field, unknown_param, unknown_object, unknown_topic,
                     unknown_scenario, unknown_session, out_of_range, bad_id, bad_path, not_found, forbidden,
                     forbidden_origin, unauthorized, rate_limited, busy, capacity, too_large, method_not_allowed, internal,
                     refused, conflict, unknown_profile, bad_http, uri_too_long, headers_too_large, http_version_not_supported]
            message: {type: string, minLength: 1}
        id: {type: [string, integer]}
        op: {const: error}
    Health:
      type: object
      additionalProperties: false
      required: [status, version, sessions, max_sessions, connections, uptime_s]
      properties:
        status: {const: ok}
        version: {type: string}
        sessions: {type: integer, minimum: 0}
        max_sessions: {type: integer, minimum: 0}
        connections: {type: integer, minimum: 0}
        uptime_s: {type: number, minimum: 0}
    ScenarioList:
      type: object
      additionalProperties: false
      required: [scenarios]
      properties:
        scenarios:
          type: array
          items:
            type: object
            additionalProperties: false
            required: [name, description, physics]
            properties:
              name: {type: string}
              description: {type: string}
              physics: {enum: [ode, either], description: 'ode: physical sessions only; either: kinematic by default, physical on request'}
    ParamSpec:
      type: object
      additionalProperties: false
      required: [key, unit, min, max, help]
      properties:
        key: {type: string}
        default: {type: number}
        value: {type: number}
        unit: {type: string}
        min: {$ref: '#/components/schemas/Num', description: 'lower bound; null: unbounded'}
        max: {$ref: '#/components/schemas/Num', description: 'upper bound; null: unbounded'}
        help: {type: string}
    ParamList:
      type: object
      additionalProperties: false
      required: [params]
      properties:
        params: {type: array, items: {$ref: '#/components/schemas/ParamSpec'}}
    CreateSession:
      type: object
      additionalProperties: false
      properties:
        scenario: {type: string, default: fig12}
        object: {type: string, description: an object of the scene (default its default object)}
        physics: {enum: [ode, none], description: 'ode: the ODE world, sensors and estimator; none: the hand follows the plan exactly. Default: the scenario''s (lift and track ode, fig12 and hold none, as in graspd run); a request that conflicts with the scenario (lift with none) gets 400 conflict naming both.'}
        params: {type: object, additionalProperties: {type: number}}
        profile: {enum: [graspd, paper], default: graspd, description: 'paper: Eqns (18)-(29) with every departure off (docs/grasp-math.md), applied before params'}
    SessionSummary:
      type: object
      required: [id, scenario, object, physics, t_s, tick, paused, time_scale, clients, age_s, idle_s]
      properties:
        id: {type: string, pattern: '^([A-Za-z0-9-]{1,63}-)?s[0-9]+$', description: 'with serve --instance NAME: NAME-s<number>'}
        scenario: {type: string}
        object: {type: string}
        physics: {enum: [ode, none]}
        hardware: {type: boolean, description: 'the session drives a robot through a driver plugin (graspd serve --driver)'}
        t_s: {type: number}
        tick: {type: integer}
        paused: {type: boolean}
        time_scale: {type: number, minimum: 0.01, maximum: 1}
        clients: {type: integer, minimum: 0}
        age_s: {type: number}
        idle_s: {type: number}
    SessionCreated:
      allOf:
        - {$ref: '#/components/schemas/SessionSummary'}
        - {type: object, required: [ws_url], properties: {ws_url: {type: string}}}
    SessionList:
      type: object
      additionalProperties: false
      required: [sessions]
      properties:
        sessions: {type: array, items: {$ref: '#/components/schemas/SessionSummary'}}
    Eps:
      type: object
      required: [grasp, contact, contact_true, eps_velocity_1, eps_velocity_2, eps_force_1, eps_force_2, eps_passive_1,
                 eps_passive_2, eps_active_1, eps_active_2, joint_limit_barrier, self_collision_barrier, pad_alignment]
      additionalProperties: {$ref: '#/components/schemas/Num'}
    TelemetryFields:
      type: object
      description: One tick of a session (the WebSocket telemetry frame without op and seq).
      required: [t_s, tick, wall_ns, paused, time_scale, eps, approach_active, contact_distance_m, contact_distance_true_m,
                 theta_rad, palm, object, object_estimate, grasp_target, links, pads, drag, disturbance]
      properties:
        t_s: {type: number, description: session time (s)}
        tick: {type: integer}
        wall_ns: {type: integer, description: steady clock when the loop filled the snapshot (ns)}
        paused: {type: boolean}
        time_scale: {type: number}
        eps: {$ref: '#/components/schemas/Eps'}
        approach_active: {type: boolean}
        contact_distance_m: {type: array, items: {$ref: '#/components/schemas/Num'}, description: l_k per pad (m)}
        contact_distance_true_m: {type: array, items: {$ref: '#/components/schemas/Num'}}
        theta_rad: {type: array, items: {$ref: '#/components/schemas/Num'}, description: finger joints}
        palm: {$ref: '#/components/schemas/Pose'}
        object: {$ref: '#/components/schemas/Pose'}
        object_estimate: {$ref: '#/components/schemas/Pose'}
        grasp_target: {$ref: '#/components/schemas/Pose'}
        links: {type: array, items: {$ref: '#/components/schemas/Pose'}, description: world pose of every robot link}
        pads:
          type: object
          required: [touching, force_N, provided]
          properties:
            touching: {type: array, items: {type: number, enum: [0, 1]}}
            force_N: {type: array, items: {$ref: '#/components/schemas/Num'}}
            provided: {type: boolean, description: 'true in a physical session (tactile sensors); false without physics (zeros)'}
        drag:
          type: object
          required: [active, target_world_m, force_N]
          properties:
            active: {type: boolean}
            target_world_m: {$ref: '#/components/schemas/Vec3'}
            force_N: {$ref: '#/components/schemas/Vec3'}
        disturbance:
          type: object
          required: [force_N, count]
          properties:
            force_N: {$ref: '#/components/schemas/Vec3'}
            count: {type: integer, minimum: 0}
        safety:
          description: 'The safety layer between the planner and the driver (engine/safety); null without physics (no driver).'
          oneOf:
            - {type: 'null'}
            - type: object
              additionalProperties: false
              required: [state, fault, hardware, trips, watchdog_bad_cycles, state_age_s, limit_hits]
              properties:
                state: {enum: [UNCONFIGURED, INACTIVE, ACTIVE, FAULT]}
                fault: {enum: [none, estop, stale_state, missed_cycles, read_error, write_error, activate_error, non_finite_command]}
                hardware: {type: boolean, description: a robot's driver (else the simulation)}
                trips: {type: integer, minimum: 0, description: 'watchdog trips, driver errors and e-stops since the start'}
                watchdog_bad_cycles: {type: integer, minimum: 0, description: cycles in a row without a fresh state (or with a missed deadline)}
                state_age_s: {$ref: '#/components/schemas/Num'}
                limit_hits:
                  type: object
                  additionalProperties: false
                  required: [position, velocity, acceleration, torque]
                  description: joint-ticks in which the limit clamped the command
                  properties:
                    position: {type: integer, minimum: 0}
                    velocity: {type: integer, minimum: 0}
                    acceleration: {type: integer, minimum: 0}
                    torque: {type: integer, minimum: 0}
    TimingFields:
      type: object
      required: [stages_last_s, loop, events_dropped]
      properties:
        stages_last_s: {type: object, additionalProperties: {$ref: '#/components/schemas/Num'}}
        loop:
          type: object
          required: [ticks, missed_ticks, max_consecutive_missed, lateness_p50_s, lateness_p99_s, lateness_max_s, tick_cost_mean_s]
          properties:
            ticks: {type: integer}
            missed_ticks: {type: integer}
            max_consecutive_missed: {type: integer}
            lateness_p50_s: {type: number}
            lateness_p99_s: {type: number}
            lateness_max_s: {type: number}
            tick_cost_mean_s: {type: number}
        events_dropped: {type: integer}
    Event:
      type: object
      required: [seq, t_s, type, values]
      properties:
        seq: {type: integer, minimum: 1}
        t_s: {type: number}
        type:
          type: string
          description: >-
            The event (engine/loop/session.hpp EventType). Safety events: limit_hit (values: dof, requested value,
            limit, kind 0 position 1 velocity 2 acceleration 3 torque; once when a limit starts to clamp),
            safety_state (values: state 0 UNCONFIGURED 1 INACTIVE 2 ACTIVE 3 FAULT, fault code), watchdog_trip
            (values: fault code, bad cycles in a row, age of the latest state in s), estop.
        values: {type: array, items: {$ref: '#/components/schemas/Num'}, minItems: 6, maxItems: 6}
        op: {const: event}
    SessionDetail:
      allOf:
        - {$ref: '#/components/schemas/SessionSummary'}
        - type: object
          required: [snapshot, params, columns, recording, publish_latency_us, rows_dropped, events_dropped, recent_events]
          properties:
            snapshot:
              allOf:
                - {$ref: '#/components/schemas/TelemetryFields'}
                - {type: object, required: [timing], properties: {timing: {$ref: '#/components/schemas/TimingFields'}}}
            params: {type: object, additionalProperties: {type: number}}
            columns: {type: array, items: {type: string}}
            recording:
              type: object
              required: [rows, capacity_rows, total_rows]
              properties: {rows: {type: integer}, capacity_rows: {type: integer}, total_rows: {type: integer}}
            publish_latency_us:
              type: object
              description: 'Telemetry latency (us): p50/p99 from the loop filling the snapshot to the socket write; pickup_p50/pickup_p99 from the publisher taking the snapshot to the socket write.'
              required: [count, p50, p99]
              properties: {count: {type: integer}, p50: {type: number}, p99: {type: number}, pickup_p50: {type: number}, pickup_p99: {type: number}}
            rows_dropped: {type: integer}
            events_dropped: {type: integer}
            recent_events: {type: array, items: {$ref: '#/components/schemas/Event'}}
    Deleted:
      type: object
      additionalProperties: false
      required: [deleted]
      properties: {deleted: {type: string}}
    Ack:
      type: object
      additionalProperties: false
      required: [op, command]
      properties:
        op: {const: ack}
        command: {type: string}
        id: {type: [string, integer]}
    TelemetryExport:
      type: object
      additionalProperties: false
      required: [columns, rows]
      properties:
        columns: {type: array, items: {type: string}, minItems: 1}
        rows: {type: array, items: {type: array, items: {$ref: '#/components/schemas/Num'}}}
