"""Co-simulation of the tcpa-fmi FMUs with FMPy: scenarios, master, results, figures, report, CLI."""
