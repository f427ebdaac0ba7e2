# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""The demo orchestrator, its pictures and the soak run."""
