"""The database's schema, version by version (docs/rules.md, section 11).

``MIGRATIONS[v]`` is the SQL that takes a database from version ``v - 1`` to ``v``; a new
database runs them all in order, an older one the ones it lacks (``Database.migrate``).
A migration, once released, is never edited: a change to the schema is a new version.
"""

SCHEMA_VERSION = 10

MIGRATIONS = {
    1: """
    CREATE TABLE trials (
        id TEXT PRIMARY KEY, scenario TEXT NOT NULL, interaction TEXT NOT NULL,
        model TEXT NOT NULL, joint TEXT NOT NULL, source TEXT NOT NULL, initial_cdv INTEGER);
    CREATE TABLE trial_readings (
        trial_id TEXT NOT NULL REFERENCES trials(id), seq INTEGER NOT NULL,
        time_s REAL, value_rad REAL NOT NULL, PRIMARY KEY (trial_id, seq));
    CREATE TABLE pain_definitions (
        code TEXT PRIMARY KEY, class TEXT NOT NULL, levels TEXT NOT NULL, meaning TEXT NOT NULL);
    CREATE TABLE faulty_regions (
        model TEXT NOT NULL, joint TEXT NOT NULL, side TEXT NOT NULL,
        low REAL NOT NULL, medium REAL NOT NULL, high REAL NOT NULL,
        PRIMARY KEY (model, joint, side));
    CREATE TABLE awareness_regions (
        number INTEGER PRIMARY KEY, name TEXT NOT NULL, cdv_from INTEGER NOT NULL,
        cdv_to INTEGER NOT NULL);
    CREATE TABLE parameters (
        model TEXT NOT NULL, name TEXT NOT NULL, value TEXT NOT NULL, PRIMARY KEY (model, name));
    CREATE TABLE primitive_actions (
        name TEXT PRIMARY KEY, params TEXT NOT NULL, doc TEXT NOT NULL, plugin TEXT NOT NULL);

    CREATE TABLE runs (
        id INTEGER PRIMARY KEY AUTOINCREMENT, started REAL NOT NULL, source TEXT NOT NULL,
        trial_id TEXT, model TEXT NOT NULL, predictor TEXT NOT NULL, joint TEXT,
        plan TEXT NOT NULL, seed INTEGER NOT NULL, initial_cdv INTEGER,
        exteroceptive INTEGER NOT NULL, status TEXT NOT NULL, stop_seq INTEGER,
        finished REAL);
    CREATE TABLE beliefs (
        run_id INTEGER NOT NULL REFERENCES runs(id), seq INTEGER NOT NULL, joint TEXT NOT NULL,
        time_s REAL NOT NULL, value REAL, state TEXT NOT NULL, special TEXT,
        exteroceptive INTEGER NOT NULL, PRIMARY KEY (run_id, seq));
    CREATE TABLE predictions (
        run_id INTEGER NOT NULL, seq INTEGER NOT NULL, step INTEGER NOT NULL,
        value REAL NOT NULL, time_s REAL NOT NULL, region INTEGER NOT NULL, danger TEXT NOT NULL,
        PRIMARY KEY (run_id, seq, step));
    CREATE TABLE pain (
        run_id INTEGER NOT NULL, seq INTEGER NOT NULL, class TEXT NOT NULL, code TEXT NOT NULL,
        level TEXT NOT NULL);
    CREATE TABLE recommendations (
        run_id INTEGER NOT NULL, seq INTEGER NOT NULL, warning TEXT NOT NULL,
        interval INTEGER, mind_state TEXT NOT NULL, cdv INTEGER, region INTEGER,
        painorg REAL, sigdist REAL, consciousness_modifier TEXT, response TEXT,
        stop_now INTEGER NOT NULL, PRIMARY KEY (run_id, seq));
    CREATE TABLE goals (
        run_id INTEGER NOT NULL, seq INTEGER NOT NULL, cycle INTEGER NOT NULL,
        intention INTEGER NOT NULL, goal TEXT NOT NULL, trigger TEXT, pair TEXT,
        priority REAL);
    CREATE TABLE intentions (
        run_id INTEGER NOT NULL, seq INTEGER NOT NULL, cycle INTEGER NOT NULL,
        intention INTEGER NOT NULL, goal TEXT NOT NULL, node TEXT NOT NULL, at TEXT);
    CREATE TABLE actions (
        run_id INTEGER NOT NULL, seq INTEGER NOT NULL, cycle INTEGER NOT NULL,
        intention INTEGER NOT NULL, name TEXT NOT NULL, args TEXT NOT NULL,
        status TEXT NOT NULL, error TEXT);
    CREATE INDEX predictions_run ON predictions(run_id, seq);
    CREATE INDEX pain_run ON pain(run_id, seq);
    CREATE INDEX goals_run ON goals(run_id, seq);
    CREATE INDEX intentions_run ON intentions(run_id, seq);
    CREATE INDEX actions_run ON actions(run_id, seq);
    """,
    # 2: the empathy experiment's calibration stage stores its result
    2: """
    CREATE TABLE calibrations (
        id INTEGER PRIMARY KEY AUTOINCREMENT, name TEXT NOT NULL, made REAL NOT NULL,
        result TEXT NOT NULL);
    """,
    # 3: which profile's plans answered (asaf_bdi/profiles.py): thesis, protective, custom
    3: """
    ALTER TABLE runs ADD COLUMN profile TEXT;
    """,
    # 4: which process ran a run, so that a run left "running" by a killed process is
    # found and marked "interrupted" when the database is next opened
    4: """
    ALTER TABLE runs ADD COLUMN pid INTEGER;
    ALTER TABLE runs ADD COLUMN host TEXT;
    """,
    # 5: a run may monitor several joints (asaf-bdi run --joints): every reading's rows
    # carry their joint, and a reading is (run, seq, joint). Older runs watched one joint,
    # the run's own.
    5: """
    CREATE TABLE beliefs_v5 (
        run_id INTEGER NOT NULL REFERENCES runs(id), seq INTEGER NOT NULL, joint TEXT NOT NULL,
        time_s REAL NOT NULL, value REAL, state TEXT NOT NULL, special TEXT,
        exteroceptive INTEGER NOT NULL, PRIMARY KEY (run_id, seq, joint));
    INSERT INTO beliefs_v5 SELECT run_id, seq, joint, time_s, value, state, special,
        exteroceptive FROM beliefs;
    DROP TABLE beliefs;
    ALTER TABLE beliefs_v5 RENAME TO beliefs;
    CREATE TABLE predictions_v5 (
        run_id INTEGER NOT NULL, seq INTEGER NOT NULL, joint TEXT NOT NULL, step INTEGER NOT NULL,
        value REAL NOT NULL, time_s REAL NOT NULL, region INTEGER NOT NULL, danger TEXT NOT NULL,
        PRIMARY KEY (run_id, seq, joint, step));
    INSERT INTO predictions_v5 SELECT p.run_id, p.seq,
        COALESCE((SELECT r.joint FROM runs r WHERE r.id = p.run_id), ''), p.step, p.value,
        p.time_s, p.region, p.danger FROM predictions p;
    DROP TABLE predictions;
    ALTER TABLE predictions_v5 RENAME TO predictions;
    CREATE INDEX predictions_run ON predictions(run_id, seq);
    CREATE TABLE recommendations_v5 (
        run_id INTEGER NOT NULL, seq INTEGER NOT NULL, joint TEXT NOT NULL,
        warning TEXT NOT NULL, interval INTEGER, mind_state TEXT NOT NULL, cdv INTEGER,
        region INTEGER, painorg REAL, sigdist REAL, consciousness_modifier TEXT, response TEXT,
        stop_now INTEGER NOT NULL, PRIMARY KEY (run_id, seq, joint));
    INSERT INTO recommendations_v5 SELECT c.run_id, c.seq,
        COALESCE((SELECT r.joint FROM runs r WHERE r.id = c.run_id), ''), c.warning,
        c.interval, c.mind_state, c.cdv, c.region, c.painorg, c.sigdist,
        c.consciousness_modifier, c.response, c.stop_now FROM recommendations c;
    DROP TABLE recommendations;
    ALTER TABLE recommendations_v5 RENAME TO recommendations;
    ALTER TABLE pain ADD COLUMN joint TEXT;
    ALTER TABLE goals ADD COLUMN joint TEXT;
    ALTER TABLE intentions ADD COLUMN joint TEXT;
    ALTER TABLE actions ADD COLUMN joint TEXT;
    UPDATE pain SET joint = (SELECT r.joint FROM runs r WHERE r.id = pain.run_id);
    UPDATE goals SET joint = (SELECT r.joint FROM runs r WHERE r.id = goals.run_id);
    UPDATE intentions SET joint = (SELECT r.joint FROM runs r WHERE r.id = intentions.run_id);
    UPDATE actions SET joint = (SELECT r.joint FROM runs r WHERE r.id = actions.run_id);
    """,
    # 6: each run's plan library (Sec. 4.1.4, Table 4.1): every source file with its hash,
    # the whole program as one self-contained text (what `replay --plan-of N` reruns), and
    # its event-goal pairs
    6: """
    ALTER TABLE runs ADD COLUMN program TEXT;
    ALTER TABLE runs ADD COLUMN program_sha256 TEXT;
    CREATE TABLE run_plans (
        run_id INTEGER NOT NULL REFERENCES runs(id), file TEXT NOT NULL, sha256 TEXT NOT NULL,
        text TEXT NOT NULL, PRIMARY KEY (run_id, file));
    CREATE TABLE run_pairs (
        run_id INTEGER NOT NULL REFERENCES runs(id), idx INTEGER NOT NULL, pair TEXT NOT NULL,
        at TEXT, priority REAL NOT NULL, PRIMARY KEY (run_id, idx));
    """,
    # sweeps (asaf-bdi sweep): a grid of episode parameters times seeds, one row per
    # episode, so that a sweep resumes where it stopped
    7: """
    CREATE TABLE sweeps (
        id INTEGER PRIMARY KEY, name TEXT NOT NULL, digest TEXT NOT NULL UNIQUE,
        config TEXT NOT NULL, created REAL NOT NULL);
    CREATE TABLE sweep_episodes (
        sweep_id INTEGER NOT NULL REFERENCES sweeps(id), point INTEGER NOT NULL,
        scenario TEXT NOT NULL, seed INTEGER NOT NULL, params TEXT NOT NULL,
        summary TEXT NOT NULL, PRIMARY KEY (sweep_id, point, scenario, seed));
    """,
    # the predictions' primary key (run_id, seq, joint, step) serves every lookup by run
    # and reading; the index on (run_id, seq) only cost each of the four rows a reading
    # writes another b-tree insert (18% of the writer's SQLite work per reading)
    8: """
    DROP INDEX IF EXISTS predictions_run;
    """,
    # 9: the digest of the shipped trials and pre-defined values a database holds, so that
    # a database seeded by an older asaf-bdi takes the package's corrected copies; and
    # each reading's reassessment of a held first recommendation (Sec. 4.1.3)
    9: """
    CREATE TABLE shipped (name TEXT PRIMARY KEY, sha256 TEXT NOT NULL);
    ALTER TABLE recommendations ADD COLUMN reassessment TEXT;
    """,
    # 10: the three tables a reading writes by its primary key are clustered on it
    # (WITHOUT ROWID): a row is one b-tree insert, not two (the table's and its key's)
    10: """
    CREATE TABLE beliefs_v10 (
        run_id INTEGER NOT NULL REFERENCES runs(id), seq INTEGER NOT NULL, joint TEXT NOT NULL,
        time_s REAL NOT NULL, value REAL, state TEXT NOT NULL, special TEXT,
        exteroceptive INTEGER NOT NULL, PRIMARY KEY (run_id, seq, joint)) WITHOUT ROWID;
    INSERT INTO beliefs_v10 SELECT run_id, seq, joint, time_s, value, state, special,
        exteroceptive FROM beliefs;
    DROP TABLE beliefs;
    ALTER TABLE beliefs_v10 RENAME TO beliefs;
    CREATE TABLE predictions_v10 (
        run_id INTEGER NOT NULL, seq INTEGER NOT NULL, joint TEXT NOT NULL, step INTEGER NOT NULL,
        value REAL NOT NULL, time_s REAL NOT NULL, region INTEGER NOT NULL, danger TEXT NOT NULL,
        PRIMARY KEY (run_id, seq, joint, step)) WITHOUT ROWID;
    INSERT INTO predictions_v10 SELECT run_id, seq, joint, step, value, time_s, region, danger
        FROM predictions;
    DROP TABLE predictions;
    ALTER TABLE predictions_v10 RENAME TO predictions;
    CREATE TABLE recommendations_v10 (
        run_id INTEGER NOT NULL, seq INTEGER NOT NULL, joint TEXT NOT NULL,
        warning TEXT NOT NULL, interval INTEGER, mind_state TEXT NOT NULL, cdv INTEGER,
        region INTEGER, painorg REAL, sigdist REAL, consciousness_modifier TEXT, response TEXT,
        stop_now INTEGER NOT NULL, reassessment TEXT, PRIMARY KEY (run_id, seq, joint))
        WITHOUT ROWID;
    INSERT INTO recommendations_v10 SELECT run_id, seq, joint, warning, interval, mind_state,
        cdv, region, painorg, sigdist, consciousness_modifier, response, stop_now,
        reassessment FROM recommendations;
    DROP TABLE recommendations;
    ALTER TABLE recommendations_v10 RENAME TO recommendations;
    """,
}
