"""The package's tests register the extension's test probe (an env whose step panics on an
action above 1): the variable must be set before cep_rl is first imported."""

import os

os.environ["CEP_RL_TEST_PROBES"] = "1"
