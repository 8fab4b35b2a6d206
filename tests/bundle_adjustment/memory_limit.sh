#!/bin/sh
# memory_limit.sh KILOBYTES COMMAND [ARGS...]: runs COMMAND with its virtual memory limited
# to KILOBYTES (ulimit -v), so that an allocation beyond it fails instead of succeeding.
ulimit -v "$1" || exit 1
shift
exec "$@"
