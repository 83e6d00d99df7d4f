"""``limmt embed``: Stage II over a scored corpus, training the embedder on the clips Stage I kept."""

from __future__ import annotations

from pathlib import Path

import click
from rich.table import Table

from limmt.cli.common import counted, err, figure, json_option, print_json, print_table, progress_bar, scorer_option
from limmt.plugins import get_registry


@click.command("embed")
@click.argument("store", type=click.Path(path_type=Path))
@click.option("--config", "config_file", type=click.Path(path_type=Path),
              help="A YAML file with an 'embed:' block (a spec will do); default: pae with the paper's settings.")
@click.option("--checkpoint", "model", type=click.Path(path_type=Path),
              help="The model file to reuse, or to write after training (default: beside the store).")
@click.option("--retrain", is_flag=True, help="Train even when the model file exists, and overwrite it.")
@click.option("--split", help="Train on the kept clips of this split (clips/split); 'all': of every split. Every "
                              "clip is embedded. [default: the --config block's split, else train]")
@scorer_option
@json_option
def embed(store: Path, config_file: Path | None, model: Path | None, retrain: bool, split: str | None, scorer_name: str,
          json_: bool) -> None:
    """Embed every clip of a scored corpus (Stage II) into embeddings/<embedder>, training the model on the train
    clips Stage I kept (held-out test clips never), or reusing a saved one.

    Prints how many clips were embedded and trained on, the training's final loss and the embedding's statistics."""
    from limmt.formats.corpus import Corpus
    from limmt.pipeline.spec import EmbedSection, load_stage
    from limmt.stages.embed.embedder import make_embedder
    from limmt.stages.embed.run import embed_corpus, embed_summary
    from limmt.stages.score.scorer import scorer_roles

    registry = get_registry()
    roles = scorer_roles(registry, scorer_name)  # an unknown scorer fails before the store is opened for writing
    corpus = Corpus.open(store, writable=True)
    block = load_stage(config_file, "embed") if config_file else None
    stage_keys = set(EmbedSection.model_fields)
    embedder = make_embedder(registry, block.model_dump(exclude=stage_keys) if block else None, corpus.robot)
    trained_on = split or (block.split if block else "train") or "all"
    with progress_bar("embed") as progress:

        def fitting(stage: str, done: int, total: int, loss: float | None, unit: str = "steps") -> None:
            progress.update(done, total, what=stage, unit=unit, note="" if loss is None else f"loss {loss:.4g}")

        def embedding(done: int, total: int) -> None:
            progress.update(done, total, what="embedding", unit="clips")

        run = embed_corpus(corpus, embedder, roles, model=model, retrain=retrain,
                           split=None if trained_on == "all" else trained_on, on_fit_progress=fitting,
                           on_embed_progress=embedding)
    summary = embed_summary(corpus, run)
    if json_:
        print_json(summary)
        return
    action = "trained on" if run.trained else "loaded (trained on"
    err.print(f"Embedded {counted(run.clips, 'clip')} into {run.column} in {run.embed_seconds:.1f} s; model {action} "
              f"{counted(run.trained_on, f'kept {trained_on} clip')}{'' if run.trained else ')'} in "
              f"{run.fit_seconds:.1f} s: {run.model}", highlight=False)
    table = Table(show_header=False, box=None)
    for label, value in {**run.fit, **summary["embedding"]}.items():
        table.add_row(label.replace("_", " "), figure(value))
    print_table(table)

