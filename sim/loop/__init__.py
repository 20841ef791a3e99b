"""Closing the loop with measured data (issue 6): format, residuals, candidate effects, diagnosis.

Modules: dataset (format and validation), simulate (full model, settled once), elements (force
elements added to the model), effects (the candidate library), residual (metrics), fitting
(bounded least squares and statistics), diagnose (accelerometer records), cgtable (CG tables),
report (dispatch and figures), synth (synthetic data with an undeclared effect), jobs (the
"diagnose" job kind). Nothing here imports the service.
"""
