"""The operator console: the assembly loop served as a web page (``covillm console``).

``app`` (FastAPI routes, the token gate, one websocket per page), ``session`` (one loop run at a
time in a worker thread, the e-stop, history, replay), ``operator`` (the page as the loop's
:class:`~covillm.cell.operator.Operator`), ``listener`` (the loop's events → the pages), ``hub``
(the state snapshot every page draws), ``views`` (plan card, detections, images), ``twin`` and
``real`` (the cells behind it), ``static/`` (the page). The loop never imports this package.
"""
