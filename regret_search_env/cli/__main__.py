"""``python -m regret_search_env.cli``: the ``regret-search`` command."""

from regret_search_env.cli.main import cli_entry

if __name__ == "__main__":
    raise SystemExit(cli_entry())
