"""The paper reproduced: its studies, claims, figures and report.

:mod:`~tailload.paper.studies` (the 45 case files of the eight studies and running
them), :mod:`~tailload.paper.closed_loop` (the paper's tail, actuated),
:mod:`~tailload.paper.claims` (every claim of the paper, registered with its check),
:mod:`~tailload.paper.figures` (the paper's figures from computed data),
:mod:`~tailload.paper.report` (Markdown and HTML), :mod:`~tailload.paper.reproduce`
(all of it into one directory).
"""
