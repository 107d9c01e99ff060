# Prefect logging for AssemMate stages (PREFECT_LOGGING_SETTINGS_PATH, set by
# pipeline/orchestration.py). Prefect's default, plus: the temporary server's database
# driver is silenced, since its connection clean-up at shutdown prints tracebacks that
# are noise to a user.
version: 1
disable_existing_loggers: False
formatters:
  standard:
    (): prefect.logging.formatters.PrefectFormatter
    format: "%(asctime)s.%(msecs)03d | %(levelname)-7s | %(name)s - %(message)s"
    flow_run_fmt: "%(asctime)s.%(msecs)03d | %(levelname)-7s | %(flow_run_name)s - %(message)s"
    task_run_fmt: "%(asctime)s.%(msecs)03d | %(levelname)-7s | %(task_run_name)s - %(message)s"
    datefmt: "%H:%M:%S"
  debug:
    format: "%(asctime)s.%(msecs)03d | %(levelname)-7s | %(threadName)-12s | %(name)s - %(message)s"
    datefmt: "%H:%M:%S"
handlers:
  console:
    level: 0
    class: prefect.logging.handlers.PrefectConsoleHandler
    formatter: standard
    stream: ext://sys.stderr
  api:
    level: 0
    class: prefect.logging.handlers.APILogHandler
  debug:
    level: 0
    class: prefect.logging.handlers._SafeStreamHandler
    formatter: debug
    stream: ext://sys.stderr
loggers:
  prefect:
    level: "${PREFECT_LOGGING_LEVEL}"
  prefect.flow_runs:
    level: INFO
    handlers: [api]
  prefect.task_runs:
    level: INFO
    handlers: [api]
  prefect.server:
    level: "${PREFECT_SERVER_LOGGING_LEVEL}"
  prefect.client:
    level: "${PREFECT_LOGGING_LEVEL}"
  prefect._internal:
    level: "${PREFECT_INTERNAL_LOGGING_LEVEL}"
    propagate: false
    handlers: [debug]
  uvicorn:
    level: "${PREFECT_SERVER_LOGGING_LEVEL}"
    handlers: [console]
    propagate: false
  fastapi:
    level: "${PREFECT_SERVER_LOGGING_LEVEL}"
    handlers: [console]
    propagate: false
  sqlalchemy:
    level: CRITICAL
    propagate: false
  aiosqlite:
    level: CRITICAL
    propagate: false
root:
  level: WARNING
  handlers: [console]
