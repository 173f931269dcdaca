"""``fspgen experiment``: the paper's grid (methods × leg counts × seeds) from one command.

``grid.py`` runs the cells (each exactly ``fspgen train`` with the method's budget, then the
evaluation, the per-iteration time and the C export's ns/step; finished cells are skipped,
interrupted ones resumed); ``report.py`` writes results.csv and tables.md (Tables I–III, the
paper's value beside ours); ``figures.py`` draws Figures 4–6 and a GIF per method. Methods and
their budgets come from the training registry, so a new method needs no change here.
"""
