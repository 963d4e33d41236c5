"""``mocapgeo cluster``: hierarchical clustering of a distance matrix or of motion files."""

from __future__ import annotations

import json
import os

import click
from click.core import ParameterSource

from mocapgeo import __version__
from mocapgeo.cli import common
from mocapgeo.cli.common import (
    FiniteFloat,
    examples,
    expand_inputs,
    force_option,
    kernels_notice,
    make_folders,
    refuse_inputs_as_outputs,
    reporter,
    verbosity_options,
)
from mocapgeo.cli.distance import distance_options
from mocapgeo.errors import MocapError

#: the default linkage (chosen on subject 16: README.md, "Default linkage")
DEFAULT_METHOD = "average"
#: extensions read as a distance matrix rather than as motions
MATRIX_EXTENSIONS = (".csv", ".json")
#: extensions --plot can write
PLOT_EXTENSIONS = (".png", ".svg", ".pdf")


@click.command("cluster", epilog=examples(
    "mocapgeo cluster takes/ -k 4 --plot tree.png       # distances computed first",
    "mocapgeo distance takes/ -o d.csv && mocapgeo cluster d.csv -k 4 -o clusters.csv",
    "mocapgeo cluster d.csv --threshold 0.5 --labels labels.tsv"))
@click.argument("inputs", nargs=-1, required=True)
@click.option("--method", type=click.Choice(["average", "complete", "single", "ward"]),
              default=DEFAULT_METHOD, show_default=True, help="Linkage method.")
@click.option("-k", "--clusters", "k", type=click.IntRange(min=1), default=None,
              help="Cut the tree into K clusters.")
@click.option("--threshold", type=FiniteFloat(min=0), default=None,
              help="Cut the tree at height T (items merged at <= T share a cluster).")
@click.option("--labels", "labels_path", type=click.Path(dir_okay=False), default=None,
              help="TSV name<TAB>label: score the clusters (ARI, NMI, purity, 1-NN).")
@click.option("-o", "--output", default="-", show_default=True,
              help="Clusters file: .csv (name, cluster) or .json (clusters, tree, Newick, "
                   "scores); '-' = stdout.")
@click.option("--format", "fmt_name", type=click.Choice(["csv", "json"]), default=None,
              help="Format of -o (default: from its extension; csv on stdout).")
@click.option("--tree", "tree_path", default=None,
              help="Write the dendrogram as a nested JSON tree to this file.")
@click.option("--newick", "newick_path", default=None,
              help="Write the dendrogram as Newick (branch lengths) to this file.")
@click.option("--plot", "plot_path", default=None,
              help="Draw the dendrogram (labels coloured) and the ordered heatmap "
                   "(.png, .svg, .pdf; needs matplotlib).")
@click.option("--html", "html_path", default=None,
              help="Write a page with the dendrogram and the ordered heatmap; clicking a "
                   "name plays that motion (motion inputs).")
@distance_options
@force_option
@verbosity_options
@click.pass_context
def cluster(ctx, inputs, method, k, threshold, labels_path, output, fmt_name, tree_path,
            newick_path, plot_path, html_path, metric, samples, channels, root_weight,
            heading_weight, route_weight, features, joint_map, smooth, asf, cache_dir, jobs, force, quiet,
            verbose):
    """Group motions into families: a tree of which takes are most alike, cut into clusters.

    Input: a distance matrix (CSV/JSON from `mocapgeo distance`, '-' = stdin), or motion
    files, folders and .npz indexes (their distances are computed first, with the same
    options as `distance`).  Writes each take's cluster (-o), and a summary on stderr; with
    --labels (your own names for the takes) it also scores how well the clusters match them.
    """
    from mocapgeo.io.atomic import write_text
    from mocapgeo.library import cluster as cl

    rep = reporter(quiet, verbose)
    if k is not None and threshold is not None:
        raise click.UsageError("give -k or --threshold, not both")
    if plot_path and os.path.splitext(plot_path)[1].lower() not in PLOT_EXTENSIONS:
        raise click.UsageError(f"--plot must end in {', '.join(PLOT_EXTENSIONS)}")
    fmt_out = fmt_name or _format_of(output)

    named = [p for p in inputs if p != "-"]
    try:
        named = expand_inputs(named, extensions=(".amc", ".bvh", ".npz")) if named else []
    except MocapError:
        pass  # reported when the inputs are read
    outs = [("-o", output), ("--tree", tree_path), ("--newick", newick_path),
            ("--plot", plot_path), ("--html", html_path)]
    refuse_inputs_as_outputs(outs, named + ([labels_path] if labels_path else []), asf, force)
    make_folders([p for _, p in outs])

    distance_args = {"metric": metric, "samples": samples, "channels": channels,
                     "root_weight": root_weight, "heading_weight": heading_weight,
                     "route_weight": route_weight, "features": features,
                     "joint_map": joint_map, "smooth": smooth, "asf": asf,
                     "cache_dir": cache_dir, "jobs": jobs}
    dm, source = _read_inputs(ctx, inputs, distance_args, rep)
    labels = None
    if labels_path:
        from mocapgeo.io import read_text
        from mocapgeo.io.labels import match_labels, read_labels

        labels = match_labels(dm.names, read_labels(read_text(labels_path), labels_path),
                              labels_path)
    try:
        result = cl.cluster_matrix(dm.matrix, dm.names, method, k=k, threshold=threshold,
                                   labels=labels)
    except ValueError as e:
        raise MocapError(str(e), source) from None

    _summary(rep, result, dm.metric)
    texts = [(output, cl.dumps_clustering(result, fmt_out, metric=dm.metric, source=source,
                                          version=__version__))]
    if tree_path:
        texts.append((tree_path, json.dumps(cl.tree(result.Z, result.names), sort_keys=True,
                                            indent=1, allow_nan=False) + "\n"))
    if newick_path:
        texts.append((newick_path, cl.newick(result.Z, result.names) + "\n"))
    if plot_path:
        from mocapgeo.plot.cluster import save_cluster_figure

        what = "stdin" if source == "<stdin>" else (
            f"{len(dm.names)} motions" if source == "motions" else os.path.basename(source))
        title = (f"{what}: {dm.metric or 'distance'} distances, {method} linkage, "
                 f"{result.k} cluster{'s' if result.k != 1 else ''}")
        save_cluster_figure(plot_path, result, dm.matrix, title=title, metric=dm.metric or "")
    if html_path:
        from mocapgeo.view.html import write
        from mocapgeo.view.pages import cluster_page

        motions = {} if source != "motions" else _motions_of(inputs, dm.names, asf)
        write(cluster_page(result, dm.matrix, motions,
                           title=f"{dm.metric or 'distance'}, {method} linkage"), html_path)
    for path, text in reversed(texts):  # stdout last, after every file is in place
        write_text(path, text)
    return 0


def _format_of(path: str) -> str:
    if path == "-":
        return "csv"
    ext = os.path.splitext(path)[1].lower().lstrip(".")
    if ext not in ("csv", "json"):
        raise click.UsageError(f"cannot tell the format of {path!r} from its extension "
                               "(use .csv or .json, or --format)")
    return ext


def _is_matrix(path: str) -> bool:
    """A distance-matrix file (an .npz is one when it says so; else it is a motion index)."""
    from mocapgeo.io.matrix import is_npz_matrix

    return path == "-" or os.path.splitext(path)[1].lower() in MATRIX_EXTENSIONS or \
        is_npz_matrix(path)


def _read_inputs(ctx, inputs, distance_args, rep):
    """(DistanceMatrix, source name): one matrix file / stdin, or the matrix of motion files."""
    from mocapgeo.io.matrix import read_matrix

    matrices = [p for p in inputs if _is_matrix(p)]
    if matrices:
        if len(inputs) != 1:
            raise click.UsageError("give one distance matrix (or '-'), or motion files, "
                                   "not both or several matrices")
        given = [name for name in distance_args
                 if ctx.get_parameter_source(name) == ParameterSource.COMMANDLINE]
        if given:
            rep.note("mocapgeo: note: the distance options (" + ", ".join(given) + ") only "
                     "apply to motion inputs; the matrix is used as it is")
        dm = read_matrix(inputs[0])
        rep.detail(f"read a {len(dm.names)} x {len(dm.names)} {dm.metric} matrix "
                   f"from {inputs[0]}")
        return dm, "<stdin>" if inputs[0] == "-" else inputs[0]

    paths = expand_inputs(inputs, extensions=(".amc", ".bvh", ".npz"))
    if len(paths) < 2 and not paths[0].lower().endswith(".npz"):
        raise MocapError("clustering needs at least 2 motions", paths[0])
    if distance_args["metric"] != "l2":
        kernels_notice(rep)
    return _motions_matrix(paths, distance_args, rep), "motions"


def _motions_of(inputs, names, asf) -> dict:
    """{name: Motion} of the motion files among ``inputs`` that the matrix names."""
    from mocapgeo.io import load
    from mocapgeo.library.dataset import _display_names

    files = [p for p in expand_inputs(inputs, extensions=(".amc", ".bvh", ".npz"))
             if not p.lower().endswith(".npz")]
    wanted = set(names)
    return {n: load(p, asf) for n, p in zip(_display_names(files), files) if n in wanted}


def _motions_matrix(paths, a, rep):
    """The distance matrix of motion files, computed as ``mocapgeo distance`` does."""
    from mocapgeo.body.roles import load_joint_map
    from mocapgeo.library import distance as dist

    opts = dist.options(a["metric"], a["samples"], a["channels"], a["root_weight"],
                        a["heading_weight"], a["route_weight"], a["features"],
                        load_joint_map(a["joint_map"]).pairs, smooth=a["smooth"])
    with common.Progress(rep, f"{a['metric']} pairs") as bar:
        return dist.distance_matrix(paths, opts, jobs=common.n_jobs(a["jobs"]), cache=a["cache_dir"],
                                    progress=bar, on_failure=rep.error, asf=a["asf"])


def _summary(rep, c, metric):
    """One or two lines on stderr: the clustering and, with labels, its scores."""
    sizes = [int((c.clusters == i).sum()) for i in range(1, c.k + 1)]
    fit = ("undefined (the distances do not vary)" if c.cophenetic is None
           else f"{c.cophenetic:.3f}")
    rep.note(f"{len(c.names)} motions, {metric + ' distances, ' if metric else ''}{c.method} "
             f"linkage: {c.k} clusters (sizes {', '.join(map(str, sizes))}), cophenetic "
             f"correlation {fit}")
    if c.scores is not None:
        s = c.scores
        rep.note(f"against the labels ({len(set(c.labels))} classes): ARI {s['ari']:.3f}, "
                 f"NMI {s['nmi']:.3f}, purity {s['purity']:.3f}, 1-NN accuracy {s['nn1']:.3f}")
