from tests.worker.fixtures import db_url, engine_ready, pg_url  # noqa: F401 - pytest fixtures
