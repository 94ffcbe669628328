asyncapi: 3.0.0
info:
  title: graspd WebSocket API
  version: 0.1.0
  description: |
    One WebSocket per client and session at `/api/v1/sessions/{id}/ws`, JSON text frames with the
    envelope `{"op": ..., "id": ...}` (rosbridge style: the id, a string or an integer, is repeated in
    the reply or error). On connect the server sends `hello`. Clients `subscribe` to `telemetry`,
    `events` and `timing` with a `rate_hz` up to 120. Every command is acknowledged (`ack`) or
    refused (`error` with a code and a reason).

    Flow control: telemetry (and timing) keep only the newest frame per client (stale telemetry
    frames are dropped and counted in `status`); events and replies are reliable in a bounded queue (1024): a client that
    cannot keep up is closed with code 1008 and a reason. Messages over 65536 bytes close the
    connection with code 1009. Commands are limited to 200 per second per connection (`rate_limited`).

    Auth: with a token configured, send it as `Authorization: Bearer T`, as the subprotocol
    `graspd.token.T` (browsers; offer `graspd.v1` too) or as `?token=T`. Without it the connection
    is read-only (`role: watch`, commands get `forbidden`); a wrong token is refused with HTTP 401.
    A browser Origin outside the allow-list is refused with HTTP 403.
defaultContentType: application/json
servers:
  local:
    host: 127.0.0.1:8080
    protocol: ws
channels:
  session:
    address: /api/v1/sessions/{id}/ws
    parameters:
      id: {description: 'session id, s<number>'}
    messages:
      hello: {$ref: '#/components/messages/hello'}
      telemetry: {$ref: '#/components/messages/telemetry'}
      event: {$ref: '#/components/messages/event'}
      timing: {$ref: '#/components/messages/timing'}
      status: {$ref: '#/components/messages/status'}
      ack: {$ref: '#/components/messages/ack'}
      error: {$ref: '#/components/messages/error'}
      subscribed: {$ref: '#/components/messages/subscribed'}
      unsubscribed: {$ref: '#/components/messages/unsubscribed'}
      pong: {$ref: '#/components/messages/pong'}
      subscribe: {$ref: '#/components/messages/subscribe'}
      unsubscribe: {$ref: '#/components/messages/unsubscribe'}
      ping: {$ref: '#/components/messages/ping'}
      command: {$ref: '#/components/messages/command'}
operations:
  receiveFromServer:
    action: send
    channel: {$ref: '#/channels/session'}
    summary: What the server sends.
    messages:
      - {$ref: '#/channels/session/messages/hello'}
      - {$ref: '#/channels/session/messages/telemetry'}
      - {$ref: '#/channels/session/messages/event'}
      - {$ref: '#/channels/session/messages/timing'}
      - {$ref: '#/channels/session/messages/status'}
      - {$ref: '#/channels/session/messages/ack'}
      - {$ref: '#/channels/session/messages/error'}
      - {$ref: '#/channels/session/messages/subscribed'}
      - {$ref: '#/channels/session/messages/unsubscribed'}
      - {$ref: '#/channels/session/messages/pong'}
  sendToServer:
    action: receive
    channel: {$ref: '#/channels/session'}
    summary: What a client sends.
    messages:
      - {$ref: '#/channels/session/messages/subscribe'}
      - {$ref: '#/channels/session/messages/unsubscribe'}
      - {$ref: '#/channels/session/messages/ping'}
      - {$ref: '#/channels/session/messages/command'}
components:
  messages:
    hello: {payload: {$ref: '#/components/schemas/Hello'}}
    telemetry: {payload: {$ref: '#/components/schemas/Telemetry'}}
    event: {payload: {$ref: 'openapi.yaml#/components/schemas/Event'}}
    timing: {payload: {$ref: '#/components/schemas/Timing'}}
    status: {payload: {$ref: '#/components/schemas/Status'}}
    ack: {payload: {$ref: 'openapi.yaml#/components/schemas/Ack'}}
    error: {payload: {$ref: '#/components/schemas/ErrorMessage'}}
    subscribed: {payload: {$ref: '#/components/schemas/Subscribed'}}
    unsubscribed: {payload: {$ref: '#/components/schemas/Subscribed'}}
    pong: {payload: {$ref: '#/components/schemas/Pong'}}
    subscribe: {payload: {$ref: '#/components/schemas/Subscribe'}}
    unsubscribe: {payload: {$ref: '#/components/schemas/Subscribe'}}
    ping: {payload: {$ref: '#/components/schemas/Ping'}}
    command: {payload: {$ref: '#/components/schemas/Command'}}
  schemas:
    Id: {type: [string, integer]}
    Vec3:
      type: array
      items: {type: number}
      minItems: 3
      maxItems: 3
    ServerMessage:
      oneOf:
        - {$ref: '#/components/schemas/Hello'}
        - {$ref: '#/components/schemas/Telemetry'}
        - {$ref: 'openapi.yaml#/components/schemas/Event'}
        - {$ref: '#/components/schemas/Timing'}
        - {$ref: '#/components/schemas/Status'}
        - {$ref: 'openapi.yaml#/components/schemas/Ack'}
        - {$ref: '#/components/schemas/ErrorMessage'}
        - {$ref: '#/components/schemas/Subscribed'}
        - {$ref: '#/components/schemas/Pong'}
    Hello:
      type: object
      required: [op, protocol, session, role, scene, params, topics, max_rate_hz, max_message_bytes, history, recent_events]
      properties:
        op: {const: hello}
        protocol: {const: graspd.v1}
        session: {$ref: 'openapi.yaml#/components/schemas/SessionSummary'}
        role: {enum: [control, watch]}
        scene: {$ref: '#/components/schemas/Scene'}
        params: {type: array, items: {$ref: 'openapi.yaml#/components/schemas/ParamSpec'}}
        topics: {type: array, items: {enum: [telemetry, events, timing]}}
        max_rate_hz: {type: number}
        max_message_bytes: {type: integer}
        history:
          type: object
          description: the last 10 s of the recording, every 20th row (50 Hz), columns as the CSV export
          required: [columns, rows, every_ticks, seconds]
          properties:
            columns: {type: array, items: {type: string}}
            rows: {type: array, items: {type: array, items: {type: [number, 'null']}}}
            every_ticks: {type: integer}
            seconds: {type: number}
        recent_events: {type: array, items: {$ref: 'openapi.yaml#/components/schemas/Event'}}
    Geometry:
      type: object
      required: [type]
      properties:
        type: {enum: [sphere, box, cylinder, capsule, ellipsoid, mesh]}
        radius_m: {type: number}
        half_length_m: {type: number}
        half_extents_m: {$ref: '#/components/schemas/Vec3'}
        radii_m: {$ref: '#/components/schemas/Vec3'}
        vertices_m: {type: array, items: {$ref: '#/components/schemas/Vec3'}}
        triangles: {type: array, items: {type: array, items: {type: integer}, minItems: 3, maxItems: 3}}
        render_vertices_m: {type: array, items: {$ref: '#/components/schemas/Vec3'}}
        render_triangles: {type: array, items: {type: array, items: {type: integer}}}
    Scene:
      type: object
      required: [frame, units, robot, objects, object, table, camera, pads, finger_joints, fingers, evaluation_names,
                 recording_columns]
      properties:
        frame: {type: string}
        units: {type: object, additionalProperties: {type: string}}
        robot:
          type: object
          required: [name, links, joints, palm_link]
          properties:
            name: {type: string}
            palm_link: {type: string}
            links:
              type: array
              items:
                type: object
                required: [name, parent_joint, visuals]
                properties:
                  name: {type: string}
                  parent_joint: {type: integer}
                  visuals:
                    type: array
                    items:
                      type: object
                      required: [geometry, link_T_geometry]
                      properties:
                        geometry: {$ref: '#/components/schemas/Geometry'}
                        link_T_geometry: {$ref: 'openapi.yaml#/components/schemas/Pose'}
                        mesh_file: {type: string}
                        mesh_scale: {$ref: '#/components/schemas/Vec3'}
                        mesh_url: {type: string, description: 'GET it for the mesh file (the format of its extension)'}
            joints:
              type: array
              items:
                type: object
                required: [name, type, parent_link, child_link, parent_T_joint, axis, lower, upper, dof]
                properties:
                  name: {type: string}
                  type: {enum: [revolute, prismatic, fixed]}
                  parent_link: {type: integer}
                  child_link: {type: integer}
                  parent_T_joint: {$ref: 'openapi.yaml#/components/schemas/Pose'}
                  axis: {$ref: '#/components/schemas/Vec3'}
                  lower: {type: number}
                  upper: {type: number}
                  dof: {type: integer}
        objects:
          type: array
          items:
            type: object
            required: [name, shape, mass_kg, color, in_session]
            properties:
              name: {type: string}
              shape: {$ref: '#/components/schemas/Geometry'}
              mass_kg: {type: number}
              color: {type: string}
              in_session: {type: boolean}
              mesh_url: {type: string, description: 'for mesh objects: GET it for the source mesh file'}
        object: {type: string}
        table:
          type: object
          required: [height_m, half_extents_m, centre_xy_m]
          properties:
            height_m: {type: number}
            half_extents_m: {$ref: '#/components/schemas/Vec3'}
            centre_xy_m: {type: array, items: {type: number}, minItems: 2, maxItems: 2}
        camera:
          type: object
          required: [world_T_camera, fov_deg]
          properties:
            world_T_camera: {$ref: 'openapi.yaml#/components/schemas/Pose'}
            fov_deg: {type: number}
        pads:
          type: array
          items:
            type: object
            required: [name, link, position_link_m, normal_link, radius_m, finger]
            properties:
              name: {type: string}
              link: {type: string}
              position_link_m: {$ref: '#/components/schemas/Vec3'}
              normal_link: {$ref: '#/components/schemas/Vec3'}
              radius_m: {type: number}
              finger: {type: integer}
        finger_joints: {type: array, items: {type: string}}
        fingers: {type: array, items: {type: string}}
        evaluation_names: {type: array, items: {type: string}}
        recording_columns:
          type: array
          description: 'The recording schema (engine/loop/recording_schema): the columns of the CSV export and of the hello''s history, in order. telemetry is the JSON pointer of the same value in a telemetry frame (/eps/grasp, /contact_distance_m/0), where the frame carries it: those telemetry members are named and ordered by this table.'
          items:
            type: object
            additionalProperties: false
            required: [name, unit, description]
            properties:
              name: {type: string}
              unit: {type: string, description: 'SI unit; 1 dimensionless, bool 0/1, enum a code'}
              description: {type: string}
              telemetry: {type: string, description: JSON pointer into a telemetry frame}
    Telemetry:
      allOf:
        - {$ref: 'openapi.yaml#/components/schemas/TelemetryFields'}
        - type: object
          required: [op, seq]
          properties:
            op: {const: telemetry}
            seq: {type: integer, minimum: 1, description: per session; gaps are frames this client did not get}
    Timing:
      allOf:
        - {$ref: 'openapi.yaml#/components/schemas/TimingFields'}
        - type: object
          required: [op, t_s]
          properties: {op: {const: timing}, t_s: {type: number}}
    Status:
      type: object
      additionalProperties: false
      required: [op, telemetry_sent, telemetry_dropped]
      properties:
        op: {const: status}
        telemetry_sent: {type: integer, minimum: 0}
        telemetry_dropped: {type: integer, minimum: 0, description: stale frames replaced by newer ones (newest-only)}
    ErrorMessage:
      allOf:
        - {$ref: 'openapi.yaml#/components/schemas/Error'}
        - {type: object, required: [op], properties: {op: {const: error}}}
    Subscribed:
      type: object
      additionalProperties: false
      required: [op, topics]
      properties:
        op: {enum: [subscribed, unsubscribed]}
        topics: {type: array, items: {enum: [telemetry, events, timing]}}
        rate_hz: {type: number, exclusiveMinimum: 0, maximum: 120}
        id: {$ref: '#/components/schemas/Id'}
    Pong:
      type: object
      additionalProperties: false
      required: [op]
      properties: {op: {const: pong}, id: {$ref: '#/components/schemas/Id'}}
    Subscribe:
      type: object
      additionalProperties: false
      required: [op, topics]
      properties:
        op: {enum: [subscribe, unsubscribe]}
        id: {$ref: '#/components/schemas/Id'}
        topics: {type: array, minItems: 1, items: {enum: [telemetry, events, timing]}}
        rate_hz: {type: number, exclusiveMinimum: 0, maximum: 120, default: 30}
    Ping:
      type: object
      additionalProperties: false
      required: [op]
      properties: {op: {const: ping}, id: {$ref: '#/components/schemas/Id'}}
    ParamsObject:
      type: object
      maxProperties: 16
      additionalProperties: {type: number}
      description: keys of GET /api/v1/params; each value within the key's range
    Command:
      description: >-
        A command; on the WebSocket or as the body of POST /sessions/{id}/commands, checked by one rule on both
        (engine::parse_command). Generated from the command structs at GET /api/v1/schema/commands; a test
        (tests/server/schema.test.mjs) checks that this list has the same ops, fields, types and ranges.
        `x-max-norm` bounds the magnitude of a vector.
      oneOf:
        - {type: object, additionalProperties: false, required: [op], properties: {op: {enum: [pause, resume, drag_end, estop, recover]}, id: {$ref: '#/components/schemas/Id'}}, description: 'estop: the safety layer holds the robot (position, zero velocity) and goes to FAULT; recover: FAULT -> INACTIVE -> ACTIVE at the next fresh state. On a hardware driver pause, step, time_scale, move_object, drag_* and disturb are refused (code refused).'}
        - type: object
          additionalProperties: false
          required: [op]
          properties:
            op: {const: step}
            id: {$ref: '#/components/schemas/Id'}
            n: {type: integer, minimum: 1, maximum: 60000, default: 1}
        - type: object
          additionalProperties: false
          required: [op]
          properties:
            op: {const: reset}
            id: {$ref: '#/components/schemas/Id'}
            scenario: {type: string, maxLength: 31, description: 'GET /api/v1/scenarios lists them; its physics must be the session''s (code conflict)'}
            params: {$ref: '#/components/schemas/ParamsObject'}
        - type: object
          additionalProperties: false
          required: [op, params]
          properties:
            op: {const: set_params}
            id: {$ref: '#/components/schemas/Id'}
            params: {$ref: '#/components/schemas/ParamsObject'}
        - type: object
          additionalProperties: false
          required: [op, point_world_m]
          properties:
            op: {const: drag_start}
            id: {$ref: '#/components/schemas/Id'}
            object: {type: string, maxLength: 63, description: must be the session's object}
            point_world_m: {$ref: '#/components/schemas/Vec3', x-max-norm: 5, description: 'grab point (m, world), |x| <= 5'}
            target_world_m: {$ref: '#/components/schemas/Vec3', x-max-norm: 5, description: 'spring target (m, world), default the grab point'}
        - type: object
          additionalProperties: false
          required: [op, target_world_m]
          properties:
            op: {const: drag_move}
            id: {$ref: '#/components/schemas/Id'}
            target_world_m: {$ref: '#/components/schemas/Vec3', x-max-norm: 5}
        - type: object
          additionalProperties: false
          required: [op, kind, vector, point_world_m]
          properties:
            op: {const: disturb}
            id: {$ref: '#/components/schemas/Id'}
            object: {type: string, maxLength: 63}
            kind: {enum: [impulse, force]}
            vector: {$ref: '#/components/schemas/Vec3', x-max-norm: 50, description: 'N s (impulse, |v| <= 5) or N (force, |v| <= 50), world'}
            point_world_m: {$ref: '#/components/schemas/Vec3', x-max-norm: 5}
            duration_s: {type: number, exclusiveMinimum: 0, maximum: 10, description: required for a force}
        - type: object
          additionalProperties: false
          required: [op, position_m]
          properties:
            op: {const: move_object}
            id: {$ref: '#/components/schemas/Id'}
            object: {type: string, maxLength: 63}
            position_m: {$ref: '#/components/schemas/Vec3', x-max-norm: 5}
            rpy_rad: {$ref: '#/components/schemas/Vec3', x-max-norm: 100}
        - type: object
          additionalProperties: false
          required: [op, scale]
          properties:
            op: {const: time_scale}
            id: {$ref: '#/components/schemas/Id'}
            scale: {type: number, minimum: 0.01, maximum: 1}
