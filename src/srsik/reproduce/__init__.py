"""The paper's section V and the cases beyond it: experiments, path-following cases, plots and
the report written by ``srsik reproduce``. The library never imports this package."""
