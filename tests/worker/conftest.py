from tests.worker.fixtures import db_url, pg_url  # noqa: F401 - pytest fixtures
