"""The paper's figures and tables, one module each, and what they share.

:mod:`~microrobot_experiments.figures.registry` is the one list of them: ``microrobot-figure``,
``microrobot-reproduce``, the table of ``docs/figures.md`` and the tests read it. Each figure
module has an ``Args`` dataclass and ``main(args)``.

Shared by the figure modules:

- :mod:`~microrobot_experiments.figures.runs`: the training runs and recorded paired tests the
  figures share (trained once, through the sweep runner);
- :mod:`~microrobot_experiments.figures.claims`: the paper's claims as seed fractions;
- :mod:`~microrobot_experiments.figures.plotting`: matplotlib set-up and the shared panels;
- :mod:`~microrobot_experiments.figures.inference`: the regression behind the inference error
  I_err of Figs. 17 and 21;
- :mod:`~microrobot_experiments.figures.reproduce`: ``microrobot-reproduce``, every step of the
  registry in order.
"""
