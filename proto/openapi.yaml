openapi: 3.1.0
info:
  title: demlab daemon API
  version: "1"
  summary: Submit 2D DEM experiments, follow them, and fetch their results.
  description: |
    Versioned under /v1; changes inside v1 are additive only. Errors are RFC 9457
    application/problem+json with a stable `code` (proto/problems.md). Authentication is
    `Authorization: Bearer <token>` unless the daemon runs in quickstart mode (no users).
servers:
  - url: http://127.0.0.1:8080
security:
  - bearer: []
paths:
  /v1/jobs:
    post:
      summary: Submit an experiment, or a campaign (body with a top-level `campaign` key)
      parameters:
        - {name: force, in: query, schema: {type: boolean}, description: run even if an identical spec already succeeded}
        - {name: priority, in: query, schema: {type: integer, minimum: -10, maximum: 10}}
        - {name: Idempotency-Key, in: header, schema: {type: string, maxLength: 200}}
      requestBody:
        required: true
        content:
          application/json:
            schema: {type: object, description: "an experiment spec (proto/schemas) or {campaign: ...}"}
      responses:
        "202": {description: queued (Location points at the job or campaign), content: {application/json: {schema: {$ref: "#/components/schemas/Accepted"}}}}
        "200": {description: identical spec already succeeded (Content-Location = that job)}
        "400": {$ref: "#/components/responses/Problem"}
        "401": {$ref: "#/components/responses/Problem"}
        "413": {$ref: "#/components/responses/Problem"}
        "415": {$ref: "#/components/responses/Problem"}
        "422": {$ref: "#/components/responses/Problem"}
        "429": {$ref: "#/components/responses/Problem"}
        "503": {$ref: "#/components/responses/Problem"}
    get:
      summary: List jobs (newest first by default), with filters and cursor pagination
      parameters:
        - {name: state, in: query, schema: {type: string}, description: "repeatable or comma-separated; OR-ed"}
        - {name: owner, in: query, schema: {type: string}}
        - {name: series, in: query, schema: {type: string}}
        - {name: n, in: query, schema: {type: integer}}
        - {name: phi, in: query, schema: {type: number}}
        - {name: gamma_o, in: query, schema: {type: number}}
        - {name: condition, in: query, schema: {type: string}}
        - {name: campaign, in: query, schema: {type: string}}
        - {name: label, in: query, schema: {type: string}, description: "the spec's label, exactly"}
        - {name: created_after, in: query, schema: {type: string, format: date-time}}
        - {name: created_before, in: query, schema: {type: string, format: date-time}}
        - {name: sort, in: query, schema: {type: string, enum: ["created_at:asc", "created_at:desc"]}}
        - {name: limit, in: query, schema: {type: integer, minimum: 1, maximum: 1000, default: 50}}
        - {name: cursor, in: query, schema: {type: string}, description: "opaque, from next_cursor"}
      responses:
        "200": {description: a page, content: {application/json: {schema: {$ref: "#/components/schemas/JobPage"}}}}
        "400": {$ref: "#/components/responses/Problem"}
  /v1/jobs/{id}:
    parameters: [{$ref: "#/components/parameters/Id"}]
    get:
      summary: Job status (ETag = revision; If-None-Match gives 304)
      responses:
        "200": {description: the job, content: {application/json: {schema: {$ref: "#/components/schemas/Job"}}}}
        "304": {description: not modified}
        "404": {$ref: "#/components/responses/Problem"}
    delete:
      summary: Cancel (queued -> cancelled; running -> cancelling -> cancelled). Durable.
      responses:
        "200": {description: cancelled (or already cancelling/cancelled)}
        "202": {description: cancelling; the runner checkpoints and stops}
        "403": {$ref: "#/components/responses/Problem"}
        "404": {$ref: "#/components/responses/Problem"}
        "409": {$ref: "#/components/responses/Problem"}
  /v1/jobs/{id}/pin:
    parameters: [{$ref: "#/components/parameters/Id"}]
    post:
      summary: Pin the job (owner only); retention never deletes a pinned job's files
      responses:
        "200": {description: the job, content: {application/json: {schema: {$ref: "#/components/schemas/Job"}}}}
        "403": {$ref: "#/components/responses/Problem"}
        "404": {$ref: "#/components/responses/Problem"}
        "409": {$ref: "#/components/responses/Problem"}
    delete:
      summary: Unpin the job (owner only)
      responses:
        "200": {description: the job, content: {application/json: {schema: {$ref: "#/components/schemas/Job"}}}}
        "403": {$ref: "#/components/responses/Problem"}
        "404": {$ref: "#/components/responses/Problem"}
  /v1/jobs/{id}/events:
    parameters: [{$ref: "#/components/parameters/Id"}]
    get:
      summary: Server-sent events (state, progress); resumable with Last-Event-ID
      parameters:
        - {name: Last-Event-ID, in: header, schema: {type: integer}}
      responses:
        "200": {description: "text/event-stream; closes after the terminal state event", content: {text/event-stream: {schema: {type: string}}}}
  /v1/results/{id}:
    parameters: [{$ref: "#/components/parameters/Id"}]
    get:
      summary: Result summary, payload size/SHA-256 and provenance
      responses:
        "200": {description: summary, content: {application/json: {schema: {$ref: "#/components/schemas/Result"}}}}
        "409": {$ref: "#/components/responses/Problem"}
  /v1/results/{id}/data:
    parameters: [{$ref: "#/components/parameters/Id"}]
    get:
      summary: The payload's datasets (path, shape, type, units, description)
      responses:
        "200": {description: the dataset list, content: {application/json: {schema: {type: object, properties: {datasets: {type: array, items: {type: object}}}}}}}
        "404": {$ref: "#/components/responses/Problem"}
        "410": {$ref: "#/components/responses/Problem"}
        "501": {$ref: "#/components/responses/Problem"}
  /v1/results/{id}/data/{dataset}:
    parameters:
      - {$ref: "#/components/parameters/Id"}
      - {name: dataset, in: path, required: true, schema: {type: string}, description: "dataset path inside the payload, e.g. profiles/sigma21: its '/' may be sent as is (the route takes the rest of the path) or percent-encoded as %2F"}
    get:
      summary: A dataset or slice as JSON (default) or CSV
      parameters:
        - {name: rows, in: query, schema: {type: string, pattern: "^[0-9]+:[0-9]+$"}}
        - {name: cols, in: query, schema: {type: string, pattern: "^[0-9]+:[0-9]+$"}}
        - {name: format, in: query, schema: {type: string, enum: [json, csv]}}
      responses:
        "200": {description: "data; ETag names the payload and the slice", content: {application/json: {schema: {type: object}}, text/csv: {schema: {type: string}}}}
        "304": {description: "not modified: If-None-Match holds the slice's ETag"}
        "400": {$ref: "#/components/responses/Problem"}
        "404": {$ref: "#/components/responses/Problem"}
        "501": {$ref: "#/components/responses/Problem"}
  /v1/results/{id}/payload:
    parameters: [{$ref: "#/components/parameters/Id"}]
    get:
      summary: The HDF5 payload (ETag = SHA-256, single Range supported; verified before serving)
      responses:
        "200": {description: file, content: {application/x-hdf5: {schema: {type: string, format: binary}}}}
        "206": {description: partial content}
        "410": {$ref: "#/components/responses/Problem"}
        "416": {$ref: "#/components/responses/Problem"}
        "500": {$ref: "#/components/responses/Problem"}
  /v1/campaigns/{id}:
    parameters: [{$ref: "#/components/parameters/Id"}]
    get:
      summary: Campaign and its job counts by state
      responses:
        "200": {description: campaign}
        "404": {$ref: "#/components/responses/Problem"}
  /v1/campaigns/{id}/analysis:
    parameters: [{$ref: "#/components/parameters/Id"}]
    get:
      summary: The paper's analyses over the payloads of the campaign's succeeded jobs
      description: >-
        Per series present (keys series_i .. series_iv): Series I microbands and shear band;
        Series II mean curve, peak, largest dilation rate; Series III folded and binned curves,
        hardening slope, rotations, spins, the correlation of local strengths at 1 % and 4 %,
        dilatancy against the gradients; Series IV Table 2. Estimates are {mean, se, n}; units
        p0 and D50. `complete` is false while jobs are pending; `skipped` names unreadable
        payloads by job id. Computed on request; the ETag names the set of payloads
        (If-None-Match gives 304).
      responses:
        "200": {description: analysis document}
        "304": {description: unchanged since the ETag}
        "404": {$ref: "#/components/responses/Problem"}
        "501": {$ref: "#/components/responses/Problem"}
  /v1/assemblies:
    get:
      summary: Assembly cache metadata
      responses:
        "200": {description: list}
  /v1/tokens/rotate:
    post:
      summary: Replace the caller's bearer token (self-service); the new one is in the answer, once
      responses:
        "200": {description: "{user, token, expires_at}: the old token no longer works; expires_at is the rotation time plus the lifetime 'demlabd user add --expires-in-days' gave (null without one)"}
        "401": {$ref: "#/components/responses/Problem"}
        "409": {$ref: "#/components/responses/Problem"}
  /v1/health:
    get:
      security: []
      summary: Liveness and build facts
      responses:
        "200": {description: ok}
  /v1/metrics:
    get:
      security: []
      summary: Prometheus text exposition
      responses:
        "200": {description: metrics, content: {text/plain: {schema: {type: string}}}}
  /v1/openapi.json:
    get:
      security: []
      summary: This document as JSON
      responses:
        "200": {description: OpenAPI 3.1}
components:
  securitySchemes:
    bearer: {type: http, scheme: bearer}
  parameters:
    Id: {name: id, in: path, required: true, schema: {type: string}}
  responses:
    Problem:
      description: RFC 9457 problem
      content:
        application/problem+json:
          schema: {$ref: "#/components/schemas/Problem"}
  schemas:
    Problem:
      type: object
      required: [type, title, status, code]
      properties:
        type: {type: string}
        title: {type: string}
        status: {type: integer}
        detail: {type: string}
        code: {type: string, description: stable code from proto/problems.md}
        errors: {type: array, items: {type: object}}
    Accepted:
      type: object
      properties:
        id: {type: string}
        state: {type: string}
        job_ids: {type: array, items: {type: string}}
        links: {type: object}
    Job:
      type: object
      required: [id, owner, state, progress, attempts, created_at]
      properties:
        id: {type: string}
        owner: {type: string}
        state: {type: string, enum: [queued, running, succeeded, failed, cancelling, cancelled]}
        priority: {type: integer}
        spec_hash: {type: string}
        spec: {type: object, description: "GET /v1/jobs/{id} only: the canonical experiment spec (defaults filled in) whose hash is spec_hash"}
        campaign_id: {type: [string, "null"]}
        progress: {type: number, minimum: 0, maximum: 1}
        strain: {type: [number, "null"]}
        eta_s: {type: [number, "null"]}
        step: {type: [integer, "null"]}
        planned_steps: {type: [integer, "null"]}
        stage: {type: [string, "null"]}
        attempts: {type: integer}
        cancel_requested: {type: boolean}
        index: {type: object, description: "series, n, phi, gamma_o, condition, seed"}
        error:
          type: [object, "null"]
          properties:
            code: {type: string}
            kind: {type: string, enum: [user, system]}
            message: {type: string}
        created_at: {type: string, format: date-time}
        started_at: {type: [string, "null"], format: date-time}
        finished_at: {type: [string, "null"], format: date-time}
        updated_at: {type: string, format: date-time}
        revision: {type: integer}
        pinned: {type: boolean, description: "a pinned job's files are never deleted by retention"}
        pinned_by: {type: string}
        pinned_at: {type: string, format: date-time}
        purged_at: {type: [string, "null"], format: date-time, description: "when retention deleted the job's files"}
        links: {type: object}
    JobPage:
      type: object
      properties:
        items: {type: array, items: {$ref: "#/components/schemas/Job"}}
        count: {type: integer}
        next_cursor: {type: [string, "null"]}
    Result:
      type: object
      properties:
        job_id: {type: string}
        summary: {type: object}
        payload:
          type: object
          properties:
            size_bytes: {type: integer}
            sha256: {type: string}
            href: {type: string}
            purged_at: {type: [string, "null"], format: date-time}
        provenance:
          type: object
          properties:
            code_version: {type: string}
            spec_hash: {type: string}
            seed: {type: [integer, "null"]}
            wall_time_s: {type: number}
            steps: {type: integer}
            attempts: {type: integer}
