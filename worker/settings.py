"""Settings shared by workers and the API, read from RUNUP_* environment variables."""

from __future__ import annotations

from pathlib import Path

from pydantic import Field
from pydantic_settings import BaseSettings, SettingsConfigDict


class WorkerSettings(BaseSettings):
    """What a worker needs; the API's `service.settings.Settings` extends this."""

    model_config = SettingsConfigDict(env_prefix="RUNUP_", env_file=None, extra="ignore")

    data_dir: Path = Field(default=Path("runup-data"), description="Jobs, terrains, SQLite file")
    database_url: str | None = Field(
        default=None,
        description="SQLAlchemy URL; default sqlite:///DATA_DIR/runup.db. "
        "PostgreSQL: postgresql+psycopg://user@host/db",
    )
    lease_seconds: float = Field(default=30.0, gt=0, description="Job lease; renewed by heartbeats")
    max_attempts: int = Field(default=3, ge=1, description="Attempts before a job fails")
    wall_time_limit: float = Field(default=6 * 3600.0, gt=0, description="Seconds per attempt")
    max_particles: int = Field(default=2_000_000, gt=0)
    max_duration: float = Field(default=3600.0, gt=0, description="Simulated seconds per job")
    checkpoint_every: int = Field(default=100, ge=1, description="Steps between checkpoints")
    poll_seconds: float = Field(default=0.5, gt=0, description="Idle worker's queue poll period")
    worker_heartbeat_file: Path | None = Field(
        default=None, description="Touched every few seconds by a live worker (health checks)"
    )

    @property
    def resolved_database_url(self) -> str:
        if self.database_url:
            return self.database_url
        return f"sqlite:///{(self.data_dir / 'runup.db').resolve()}"

    @property
    def jobs_dir(self) -> Path:
        return self.data_dir / "jobs"

    @property
    def terrains_dir(self) -> Path:
        return self.data_dir / "terrains"
