"""A sphinx-gallery image scraper for the toolkit's figures (docs/conf.py names it)."""


def library_figures(block, block_vars, gallery_conf):
    """Scrape the figures an example holds in its variables.

    The toolkit draws on Agg canvases without pyplot (`profiles.plotting.new_figure`), so
    sphinx-gallery's matplotlib scraper, which asks pyplot for its figures, never sees
    ``fig = platoon.plots.convoy_figure(response)``. This one saves every Figure bound to a
    name of the example that it has not saved before, in the order the names were bound;
    figures made with pyplot (a manager, a figure number) are the matplotlib scraper's.
    """
    from matplotlib.figure import Figure
    from sphinx_gallery.scrapers import figure_rst

    seen = block_vars.setdefault("_library_figures_seen", set())
    paths = []
    for value in list(block_vars["example_globals"].values()):
        if (isinstance(value, Figure) and id(value) not in seen
                and getattr(value.canvas, "manager", None) is None
                and getattr(value, "number", None) is None):  # pyplot's keep their number when closed
            seen.add(id(value))
            path = next(block_vars["image_path_iterator"])
            value.savefig(path, dpi=100)
            paths.append(path)
    return figure_rst(paths, gallery_conf["src_dir"])
