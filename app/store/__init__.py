"""The store: SQLAlchemy models, sessions and the job queue. No FastAPI, no PyBullet here."""
