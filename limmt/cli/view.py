"""``limmt view``: browse a corpus store in the browser, served from this machine."""

from __future__ import annotations

from pathlib import Path

import click

from limmt.cli.common import err
from limmt.errors import LimmtError

DEFAULT_PORT = 8765


@click.command("view")
@click.argument("target", metavar="STORE|RUN_DIR", type=click.Path(path_type=Path))
@click.option("--selection", help="Start with the table filtered to this selection's clips.")
@click.option("--beside", type=click.Path(path_type=Path), metavar="HUMAN_STORE",
              help="A human store: play each robot clip beside the human clip it was retargeted from (the clip of the "
                   "same name and file there).")
@click.option("--port", type=click.IntRange(0, 65535), default=DEFAULT_PORT, show_default=True,
              help="The port to serve on; 0 picks a free one.")
@click.option("--host", default="127.0.0.1", show_default=True,
              help="The address to serve on. Anything but a loopback address lets other machines read the corpus.")
@click.option("--no-browser", is_flag=True, help="Print the URL without opening a browser.")
def view(target: Path, selection: str | None, beside: Path | None, port: int, host: str, no_browser: bool) -> None:
    """Serve a page to browse STORE, or the store of RUN_DIR (a run directory of `limmt apply`): the clip table
    with every per-clip column, its selections, a filter taking `limmt corpus ls --where` expressions, sorting by a
    column and, for a clip, its Stage I reason; a run directory's page links the run's report. Prints the URL on
    stdout and serves until Ctrl-C, which stops the server and exits 0. A human store's clips play as skeletons;
    with --beside, each robot clip plays beside the human clip it was retargeted from."""
    import webbrowser

    from limmt.view.api import ViewData
    from limmt.view.server import ViewServer, is_loopback

    data = ViewData.open(target, selection=selection, beside=beside)
    try:
        server = ViewServer(data, host, port)
    except OSError as error:
        raise LimmtError(f"cannot serve on {host}:{port}: {error.strerror or error}; choose another --port "
                         f"(0 picks a free one) or --host") from None
    if not is_loopback(host):
        err.print(f"Warning: serving on {host}, beyond this machine: anyone who can reach "
                  f"{host}:{server.server_address[1]} can read {data.corpus.path}", style="yellow", markup=False,
                  highlight=False)
    click.echo(server.url)
    if not no_browser:
        webbrowser.open(server.url)
    try:
        server.serve_forever()
    except KeyboardInterrupt:
        # Ctrl-C is how a server is meant to stop, not a step cut short: nothing was being written.
        err.print(f"Stopped serving {data.corpus.path}", markup=False, highlight=False)
    finally:
        server.server_close()
