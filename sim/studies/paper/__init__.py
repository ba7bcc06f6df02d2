"""The paper's study (``armctl compare``): every law on every case under each reading,
with the paper's tables beside ours and its claims judged.

spec (:class:`~sim.studies.paper.spec.PaperSpec`), run, result (``results.json``), report
(text tables), report_page (``report.html``), figures (Figs. 5-9); published (the paper's
own tables and distances to them), criteria and claims (the claims, second edition).
"""
