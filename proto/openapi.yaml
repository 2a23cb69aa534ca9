openapi: 3.1.0
info:
  title: demlab daemon API
  version: "1"
  summary: Submit 2D DEM experiments, follow them, and fetch their results.
  description: |
    Versioned under /v1; changes inside v1 are additive only. Errors are RFC 9457
    application/problem+json with a stable `code` (proto/problems.md). Authentication is
    `Authorization: Bearer <token>` unless the daemon runs in quickstart mode (no users: loopback
    only, every request is user `local`, no token needed), hence the two alternatives of the
    top-level `security`.

    Every path answers a method it does not have with 405 (`Allow` lists those it has); every
    operation that needs a token answers 401 without a valid one. Checked in CI: the document
    by tests/contract/openapi_lint.mjs (swagger-parser), the live daemon's answers to every
    operation, error cases included, by tests/contract/openapi_live.mjs.
servers:
  - url: http://127.0.0.1:8080
security:
  - {}
  - bearer: []
paths:
  /v1/jobs:
    post:
      operationId: submitJob
      summary: Submit an experiment, or a campaign (body with a top-level `campaign` key)
      parameters:
        - {name: force, in: query, schema: {type: boolean}, description: "run even if an identical spec already succeeded"}
        - {name: priority, in: query, schema: {type: integer, minimum: -10, maximum: 10}}
        - {name: Idempotency-Key, in: header, schema: {type: string, minLength: 1, maxLength: 200, pattern: "^[!-~]+$"}, description: "the same key with the same body replays the first answer (scoped per user)"}
      requestBody:
        required: true
        content:
          application/json:
            schema:
              oneOf:
                - $ref: "schemas/experiment.schema.json"
                - $ref: "schemas/campaign.schema.json"
      responses:
        "202":
          description: "queued, after commit (Location points at the job or campaign)"
          headers:
            Location: {$ref: "#/components/headers/Location"}
            Idempotent-Replayed: {$ref: "#/components/headers/IdempotentReplayed"}
          content: {application/json: {schema: {$ref: "#/components/schemas/Accepted"}}}
        "200":
          description: "an identical spec already succeeded (Content-Location = that job); ?force=true runs it again"
          headers:
            Content-Location: {$ref: "#/components/headers/ContentLocation"}
            Idempotent-Replayed: {$ref: "#/components/headers/IdempotentReplayed"}
          content: {application/json: {schema: {$ref: "#/components/schemas/Existing"}}}
        "400": {$ref: "#/components/responses/Problem"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "405": {$ref: "#/components/responses/MethodNotAllowed"}
        "413": {$ref: "#/components/responses/Problem"}
        "415": {$ref: "#/components/responses/Problem"}
        "422": {$ref: "#/components/responses/Problem"}
        "429": {$ref: "#/components/responses/TooManyRequests"}
        "503": {$ref: "#/components/responses/Unavailable"}
    get:
      operationId: listJobs
      summary: List jobs (newest first by default), with filters and cursor pagination
      parameters:
        - name: state
          in: query
          style: form
          explode: true
          schema: {type: array, items: {$ref: "#/components/schemas/State"}}
          description: "repeatable (state=queued&state=running) or comma-separated (state=queued,running); OR-ed"
        - {name: owner, in: query, schema: {type: string}}
        - {name: series, in: query, schema: {type: string}}
        - {name: n, in: query, schema: {type: integer, minimum: 0}}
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
        "200":
          description: a page
          headers:
            Link: {$ref: "#/components/headers/Link"}
          content: {application/json: {schema: {$ref: "#/components/schemas/JobPage"}}}
        "400": {$ref: "#/components/responses/Problem"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "403": {$ref: "#/components/responses/Problem"}
        "405": {$ref: "#/components/responses/MethodNotAllowed"}
  /v1/jobs/{id}:
    parameters: [{$ref: "#/components/parameters/Id"}]
    get:
      operationId: getJob
      summary: Job status (ETag = revision; If-None-Match gives 304)
      responses:
        "200":
          description: the job, with the canonical spec it runs
          headers:
            ETag: {$ref: "#/components/headers/ETagRequired"}
            Cache-Control: {$ref: "#/components/headers/CacheControl"}
          content: {application/json: {schema: {$ref: "#/components/schemas/Job"}}}
        "304": {$ref: "#/components/responses/NotModified"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "404": {$ref: "#/components/responses/Problem"}
        "405": {$ref: "#/components/responses/MethodNotAllowed"}
    delete:
      operationId: cancelJob
      summary: Cancel (queued -> cancelled; running -> cancelling -> cancelled). Durable.
      responses:
        "200":
          description: cancelled (or already cancelling/cancelled)
          content: {application/json: {schema: {$ref: "#/components/schemas/Job"}}}
        "202":
          description: cancelling; the runner checkpoints and stops
          content: {application/json: {schema: {$ref: "#/components/schemas/Job"}}}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "403": {$ref: "#/components/responses/Problem"}
        "404": {$ref: "#/components/responses/Problem"}
        "405": {$ref: "#/components/responses/MethodNotAllowed"}
        "409": {$ref: "#/components/responses/Problem"}
  /v1/jobs/{id}/pin:
    parameters: [{$ref: "#/components/parameters/Id"}]
    post:
      operationId: pinJob
      summary: Pin the job (owner only); retention never deletes a pinned job's files
      responses:
        "200": {description: the job, content: {application/json: {schema: {$ref: "#/components/schemas/Job"}}}}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "403": {$ref: "#/components/responses/Problem"}
        "404": {$ref: "#/components/responses/Problem"}
        "405": {$ref: "#/components/responses/MethodNotAllowed"}
        "409": {$ref: "#/components/responses/Problem"}
    delete:
      operationId: unpinJob
      summary: Unpin the job (owner only)
      responses:
        "200": {description: the job, content: {application/json: {schema: {$ref: "#/components/schemas/Job"}}}}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "403": {$ref: "#/components/responses/Problem"}
        "404": {$ref: "#/components/responses/Problem"}
        "405": {$ref: "#/components/responses/MethodNotAllowed"}
  /v1/jobs/{id}/events:
    parameters: [{$ref: "#/components/parameters/Id"}]
    get:
      operationId: jobEvents
      summary: Server-sent events (state, progress, purged); resumable with Last-Event-ID
      parameters:
        - {name: Last-Event-ID, in: header, schema: {type: integer, minimum: 0}}
        - {name: last_event_id, in: query, schema: {type: integer, minimum: 0}, description: "the same, for clients that cannot set headers (EventSource)"}
      responses:
        "200":
          description: >-
            text/event-stream of events with ids from the persisted log: `state` and `progress`,
            and the events about the job's files, `pinned`, `unpinned`, `purged` (retention
            deleted them) and `integrity` (the payload failed its SHA-256 check); `: keep-alive`
            comments in between. It closes after the terminal state event; events about the
            files logged after the job ended (a purge, typically) follow that event in the same
            read, before the close. A `progress` event's data has `progress`, `strain` (the
            driving measure), `eta_s`, `step`, `planned_steps` and `stage`, and once the packing
            is made the cell's `gamma` and `sigma21` (p0) at that step: read from event 0, the
            events draw the stress-strain curve of a running job.
          headers:
            Cache-Control: {$ref: "#/components/headers/CacheControl"}
          content: {text/event-stream: {schema: {type: string}}}
        "400": {$ref: "#/components/responses/Problem"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "404": {$ref: "#/components/responses/Problem"}
        "405": {$ref: "#/components/responses/MethodNotAllowed"}
  /v1/results/{id}:
    parameters: [{$ref: "#/components/parameters/Id"}]
    get:
      operationId: getResult
      summary: Result summary, payload size/SHA-256 and provenance (also once the payload is purged)
      responses:
        "200":
          description: summary
          headers:
            ETag: {$ref: "#/components/headers/ETagRequired"}
          content: {application/json: {schema: {$ref: "#/components/schemas/Result"}}}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "404": {$ref: "#/components/responses/Problem"}
        "405": {$ref: "#/components/responses/MethodNotAllowed"}
        "409": {$ref: "#/components/responses/Problem"}
  /v1/results/{id}/data:
    parameters: [{$ref: "#/components/parameters/Id"}]
    get:
      operationId: listDatasets
      summary: The payload's datasets (path, shape, type, units, description)
      responses:
        "200": {description: the dataset list, content: {application/json: {schema: {$ref: "#/components/schemas/DatasetList"}}}}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "404": {$ref: "#/components/responses/Problem"}
        "405": {$ref: "#/components/responses/MethodNotAllowed"}
        "409": {$ref: "#/components/responses/Problem"}
        "410": {$ref: "#/components/responses/Problem"}
        "501": {$ref: "#/components/responses/Problem"}
  /v1/results/{id}/data/{dataset}:
    parameters:
      - {$ref: "#/components/parameters/Id"}
      - name: dataset
        in: path
        required: true
        schema: {type: string, pattern: "^/?[A-Za-z0-9_.-]+(/[A-Za-z0-9_.-]+)*$"}
        description: >-
          dataset path inside the payload, as the listing names it, e.g. timeseries/sigma21.
          Being one path parameter, its '/' is sent percent-encoded (timeseries%2Fsigma21); the
          daemon also takes it unencoded (/v1/results/{id}/data/timeseries/sigma21, the rest of
          the path) and a leading '/' (h5py's form).
    get:
      operationId: getDataset
      summary: A dataset or slice as JSON (default) or CSV
      parameters:
        - {name: rows, in: query, schema: {type: string, pattern: "^[0-9]+:[0-9]+$"}, description: "half-open a:b"}
        - {name: cols, in: query, schema: {type: string, pattern: "^[0-9]+:[0-9]+$"}, description: "half-open c:d"}
        - {name: format, in: query, schema: {type: string, enum: [json, csv]}, description: "csv, or Accept: text/csv"}
      responses:
        "200":
          description: "data; the ETag names the payload and the slice"
          headers:
            ETag: {$ref: "#/components/headers/ETagRequired"}
          content:
            application/json: {schema: {$ref: "#/components/schemas/Dataset"}}
            text/csv: {schema: {type: string}}
        "304": {$ref: "#/components/responses/NotModified"}
        "400": {$ref: "#/components/responses/Problem"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "404": {$ref: "#/components/responses/Problem"}
        "405": {$ref: "#/components/responses/MethodNotAllowed"}
        "406": {$ref: "#/components/responses/Problem"}
        "409": {$ref: "#/components/responses/Problem"}
        "410": {$ref: "#/components/responses/Problem"}
        "501": {$ref: "#/components/responses/Problem"}
  /v1/results/{id}/payload:
    parameters: [{$ref: "#/components/parameters/Id"}]
    get:
      operationId: getPayload
      summary: The HDF5 payload (ETag = SHA-256, single Range supported; verified before serving)
      parameters:
        - {name: Range, in: header, schema: {type: string, pattern: "^bytes="}, description: "one byte range, e.g. bytes=0-1023 or bytes=-512"}
      responses:
        "200":
          description: the file
          headers: &payload_headers
            Content-Length: {$ref: "#/components/headers/ContentLength"}
            ETag: {$ref: "#/components/headers/ETagRequired"}
            Accept-Ranges: {$ref: "#/components/headers/AcceptRanges"}
            Content-Disposition: {$ref: "#/components/headers/ContentDisposition"}
          content: {application/x-hdf5: {schema: {type: string, contentMediaType: application/x-hdf5}}}
        "206":
          description: the asked range of the file
          headers:
            Content-Length: {$ref: "#/components/headers/ContentLength"}
            ETag: {$ref: "#/components/headers/ETagRequired"}
            Accept-Ranges: {$ref: "#/components/headers/AcceptRanges"}
            Content-Disposition: {$ref: "#/components/headers/ContentDisposition"}
            Content-Range: {$ref: "#/components/headers/ContentRangeRequired"}
          content: {application/x-hdf5: {schema: {type: string, contentMediaType: application/x-hdf5}}}
        "304": {$ref: "#/components/responses/NotModified"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "404": {$ref: "#/components/responses/Problem"}
        "405": {$ref: "#/components/responses/MethodNotAllowed"}
        "409": {$ref: "#/components/responses/Problem"}
        "410": {$ref: "#/components/responses/Problem"}
        "416": {$ref: "#/components/responses/RangeNotSatisfiable"}
        "500": {$ref: "#/components/responses/Problem"}
    head:
      operationId: headPayload
      summary: The payload's headers without its bytes (Content-Length = the file's size)
      parameters:
        - {name: Range, in: header, schema: {type: string, pattern: "^bytes="}}
      responses:
        "200":
          description: the file's headers
          headers: *payload_headers
        "206":
          description: the range's headers
          headers:
            Content-Length: {$ref: "#/components/headers/ContentLength"}
            ETag: {$ref: "#/components/headers/ETagRequired"}
            Accept-Ranges: {$ref: "#/components/headers/AcceptRanges"}
            Content-Disposition: {$ref: "#/components/headers/ContentDisposition"}
            Content-Range: {$ref: "#/components/headers/ContentRangeRequired"}
        "304": {$ref: "#/components/responses/NotModified"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "404": {$ref: "#/components/responses/Problem"}
        "405": {$ref: "#/components/responses/MethodNotAllowed"}
        "409": {$ref: "#/components/responses/Problem"}
        "410": {$ref: "#/components/responses/Problem"}
        "416": {$ref: "#/components/responses/RangeNotSatisfiable"}
        "500": {$ref: "#/components/responses/Problem"}
  /v1/campaigns/{id}:
    parameters: [{$ref: "#/components/parameters/Id"}]
    get:
      operationId: getCampaign
      summary: Campaign and its job counts by state
      responses:
        "200": {description: campaign, content: {application/json: {schema: {$ref: "#/components/schemas/Campaign"}}}}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "404": {$ref: "#/components/responses/Problem"}
        "405": {$ref: "#/components/responses/MethodNotAllowed"}
  /v1/campaigns/{id}/analysis:
    parameters: [{$ref: "#/components/parameters/Id"}]
    get:
      operationId: getCampaignAnalysis
      summary: The paper's analyses over the payloads of the campaign's succeeded jobs
      description: >-
        Per series present (keys series_i .. series_iv): Series I microbands and shear band;
        Series II mean curve, peak, largest dilation rate; Series III folded and binned curves,
        hardening slope, rotations, spins, the correlation of local strengths at 1 % and 4 %,
        dilatancy against the gradients; Series IV Table 2. Estimates are {mean, se, n}; units
        p0 and D50. `complete` is false while jobs are pending; `skipped` names unreadable
        payloads by job id. Computed on request; the ETag names the set of payloads
        and the counts of pending, failed or cancelled and purged jobs (If-None-Match gives
        304).
      responses:
        "200":
          description: analysis document
          headers:
            ETag: {$ref: "#/components/headers/ETagRequired"}
            Cache-Control: {$ref: "#/components/headers/CacheControl"}
          content: {application/json: {schema: {$ref: "#/components/schemas/CampaignAnalysis"}}}
        "304": {$ref: "#/components/responses/NotModified"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "404": {$ref: "#/components/responses/Problem"}
        "405": {$ref: "#/components/responses/MethodNotAllowed"}
        "501": {$ref: "#/components/responses/Problem"}
  /v1/assemblies:
    get:
      operationId: listAssemblies
      summary: Assembly cache metadata
      responses:
        "200": {description: list, content: {application/json: {schema: {$ref: "#/components/schemas/AssemblyList"}}}}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "405": {$ref: "#/components/responses/MethodNotAllowed"}
  /v1/tokens/rotate:
    post:
      operationId: rotateToken
      summary: Replace the caller's bearer token (self-service); the new one is in the answer, once
      security:
        - bearer: []
      responses:
        "200":
          description: "the old token no longer works; expires_at is the rotation time plus the lifetime 'demlabd user add --expires-in-days' gave (null without one)"
          headers:
            Cache-Control: {$ref: "#/components/headers/CacheControl"}
          content: {application/json: {schema: {$ref: "#/components/schemas/RotatedToken"}}}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "405": {$ref: "#/components/responses/MethodNotAllowed"}
        "409": {$ref: "#/components/responses/Problem"}
  /v1/health:
    get:
      operationId: health
      security: []
      summary: Liveness and build facts
      responses:
        "200": {description: ok, content: {application/json: {schema: {$ref: "#/components/schemas/Health"}}}}
        "405": {$ref: "#/components/responses/MethodNotAllowed"}
  /v1/metrics:
    get:
      operationId: metrics
      security: []
      summary: Prometheus text exposition
      responses:
        "200": {description: metrics, content: {text/plain: {schema: {type: string}}}}
        "405": {$ref: "#/components/responses/MethodNotAllowed"}
  /v1/openapi.json:
    get:
      operationId: openapi
      security: []
      summary: "This document as JSON (the request body's schemas from proto/schemas bundled into components)"
      responses:
        "200": {description: OpenAPI 3.1, content: {application/json: {schema: {type: object, required: [openapi, paths]}}}}
        "405": {$ref: "#/components/responses/MethodNotAllowed"}
components:
  securitySchemes:
    bearer:
      type: http
      scheme: bearer
      description: "a token from 'demlabd user add NAME' (rotated by POST /v1/tokens/rotate); not needed in quickstart mode (no users)"
  parameters:
    Id: {name: id, in: path, required: true, schema: {type: string, minLength: 1}}
  headers:
    ETagRequired: {required: true, schema: {type: string, pattern: "^\"[^\"]*\"$"}, description: "strong entity tag"}
    CacheControl: {schema: {type: string}, description: "no-cache (revalidate with the ETag), or no-store for a token"}
    Location: {required: true, schema: {type: string, pattern: "^/v1/(jobs|campaigns)/[^/]+$"}}
    ContentLocation: {required: true, schema: {type: string, pattern: "^/v1/jobs/[^/]+$"}}
    IdempotentReplayed: {schema: {type: string, const: "true"}, description: "the answer is the first one's, replayed for the same Idempotency-Key and body"}
    Link: {schema: {type: string, pattern: "rel=\"next\"$"}, description: "the next page, when there is one"}
    RetryAfter: {schema: {type: integer, minimum: 0}, description: seconds}
    RetryAfterRequired: {required: true, schema: {type: integer, minimum: 0}, description: seconds}
    WWWAuthenticate: {required: true, schema: {type: string, pattern: "^Bearer "}}
    Allow: {required: true, schema: {type: string, pattern: "^[A-Z]+(, [A-Z]+)*$"}, description: "the methods this path has"}
    ContentLength: {required: true, schema: {type: integer, minimum: 0}, description: "the bytes of the file (of the range for 206); HEAD too"}
    AcceptRanges: {required: true, schema: {type: string, const: bytes}}
    ContentDisposition: {required: true, schema: {type: string, pattern: "^attachment; filename="}}
    ContentRangeRequired: {required: true, schema: {type: string, pattern: "^bytes ([0-9]+-[0-9]+|\\*)/[0-9]+$"}}
  responses:
    Problem:
      description: RFC 9457 problem
      content:
        application/problem+json:
          schema: {$ref: "#/components/schemas/Problem"}
    Unauthorized:
      description: "no token, or an unknown, revoked or expired one (demlab.auth.001 / .002)"
      headers:
        WWW-Authenticate: {$ref: "#/components/headers/WWWAuthenticate"}
      content:
        application/problem+json:
          schema: {$ref: "#/components/schemas/Problem"}
    MethodNotAllowed:
      description: "the path exists, not with this method (demlab.request.005); Allow lists its methods"
      headers:
        Allow: {$ref: "#/components/headers/Allow"}
      content:
        application/problem+json:
          schema: {$ref: "#/components/schemas/Problem"}
    TooManyRequests:
      description: "a per-user quota (demlab.limits.005); Retry-After for the queued-jobs cap"
      headers:
        Retry-After: {$ref: "#/components/headers/RetryAfter"}
      content:
        application/problem+json:
          schema: {$ref: "#/components/schemas/Problem"}
    Unavailable:
      description: "draining for shutdown, or over a connection or body budget"
      headers:
        Retry-After: {$ref: "#/components/headers/RetryAfter"}
      content:
        application/problem+json:
          schema: {$ref: "#/components/schemas/Problem"}
    RangeNotSatisfiable:
      description: "the Range is outside the file or has several ranges (demlab.request.009)"
      headers:
        Content-Range: {$ref: "#/components/headers/ContentRangeRequired"}
      content:
        application/problem+json:
          schema: {$ref: "#/components/schemas/Problem"}
    NotModified:
      description: "not modified: If-None-Match holds the current ETag"
      headers:
        ETag: {$ref: "#/components/headers/ETagRequired"}
  schemas:
    State: {type: string, enum: [queued, running, succeeded, failed, cancelling, cancelled]}
    Problem:
      type: object
      required: [type, title, status, code]
      properties:
        type: {type: string, pattern: "^urn:demlab:problem:"}
        title: {type: string}
        status: {type: integer, minimum: 400, maximum: 599}
        detail: {type: string}
        code: {type: string, pattern: "^demlab\\.[a-z]+\\.[0-9]{3}$", description: stable code from proto/problems.md}
        pointer: {type: string}
        errors: {type: array, items: {type: object}}
    Links:
      type: object
      additionalProperties: {type: string}
    Accepted:
      type: object
      required: [id, state, links]
      properties:
        id: {type: string}
        state: {const: queued}
        job_ids: {type: array, items: {type: string}, description: "a campaign's jobs"}
        links: {$ref: "#/components/schemas/Links"}
    Existing:
      type: object
      required: [id, state, existing]
      properties:
        id: {type: string}
        state: {const: succeeded}
        existing: {const: true}
        detail: {type: string}
        links: {$ref: "#/components/schemas/Links"}
    Job:
      type: object
      required: [id, owner, state, progress, attempts, created_at]
      properties:
        id: {type: string}
        owner: {type: string}
        state: {$ref: "#/components/schemas/State"}
        priority: {type: integer}
        spec_hash: {type: string}
        spec: {type: object, description: "GET /v1/jobs/{id} only: the canonical experiment spec (defaults filled in) whose hash is spec_hash"}
        campaign_id: {type: [string, "null"]}
        campaign_name: {type: [string, "null"], description: "the campaign's name (its request's campaign.name)"}
        label: {type: [string, "null"]}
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
        pinned_by: {type: [string, "null"]}
        pinned_at: {type: [string, "null"], format: date-time}
        purged_at: {type: [string, "null"], format: date-time, description: "when retention deleted the job's files"}
        links: {$ref: "#/components/schemas/Links"}
    JobPage:
      type: object
      required: [items, count, next_cursor]
      properties:
        items: {type: array, items: {$ref: "#/components/schemas/Job"}}
        count: {type: integer}
        next_cursor: {type: [string, "null"]}
    Result:
      type: object
      required: [job_id, summary, payload, provenance]
      properties:
        job_id: {type: string}
        summary: {type: object}
        spec: {type: object}
        payload:
          type: object
          required: [size_bytes, sha256, href]
          properties:
            size_bytes: {type: integer}
            sha256: {type: string, pattern: "^[0-9a-f]{64}$"}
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
        links: {$ref: "#/components/schemas/Links"}
    DatasetList:
      type: object
      required: [job_id, datasets]
      properties:
        job_id: {type: string}
        datasets:
          type: array
          items:
            type: object
            required: [path, dims, dtype]
            properties:
              path: {type: string}
              dims: {type: array, items: {type: integer, minimum: 0}}
              dtype: {type: string}
              units: {type: string}
              description: {type: string}
    Dataset:
      type: object
      required: [dataset, dims, rows, cols, data]
      properties:
        dataset: {type: string}
        dims: {type: array, items: {type: integer, minimum: 0}}
        rows: {type: array, items: {type: integer}, minItems: 2, maxItems: 2}
        cols: {type: array, items: {type: integer}, minItems: 2, maxItems: 2}
        dtype: {type: string}
        units: {type: string}
        description: {type: string}
        data:
          type: array
          description: "a 1-D slice's values, or a 2-D slice's rows"
          items: {anyOf: [{type: [number, "null"]}, {type: array, items: {type: [number, "null"]}}]}
    Campaign:
      type: object
      required: [id, owner, job_count, states, done]
      properties:
        id: {type: string}
        owner: {type: string}
        name: {type: string}
        job_count: {type: integer}
        states: {type: object, additionalProperties: {type: integer}}
        done: {type: boolean}
        created_at: {type: string, format: date-time}
        campaign: {type: object}
        links: {$ref: "#/components/schemas/Links"}
    CampaignAnalysis:
      type: object
      required: [campaign, jobs, complete]
      properties:
        campaign: {type: string}
        complete: {type: boolean}
        jobs:
          type: object
          properties:
            total: {type: integer}
            analysed_payloads: {type: integer}
            pending: {type: integer}
            failed_or_cancelled: {type: integer}
            purged: {type: array, items: {type: string}}
        skipped:
          type: array
          description: "payloads that could not be analysed"
          items: {type: object, required: [name, reason], properties: {name: {type: string}, reason: {type: string}}}
        series_i: {type: object}
        series_ii: {type: object}
        series_iii: {type: object}
        series_iv: {type: object}
        links: {$ref: "#/components/schemas/Links"}
    AssemblyList:
      type: object
      required: [items, count]
      properties:
        items:
          type: array
          items:
            type: object
            properties:
              hash: {type: string}
              metadata: {type: object}
              size_bytes: {type: [integer, "null"]}
        count: {type: integer}
    RotatedToken:
      type: object
      required: [user, token, expires_at]
      properties:
        user: {type: string}
        token: {type: string}
        expires_at: {type: [string, "null"], format: date-time}
    Health:
      type: object
      required: [status, code_version]
      properties:
        status: {type: string, enum: [ok, draining]}
        code_version: {type: string}
        runner: {type: string}
        spec_validation: {type: string}
        workers: {type: integer}
        busy_workers: {type: integer}
        payload_reader: {type: boolean}
        time: {type: string, format: date-time}
