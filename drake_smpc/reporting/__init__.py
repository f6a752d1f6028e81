"""What a run or a study leaves for a reader: run files, plots, tables,
the diagram's drawing, the Meshcat replay, progress bars.
"""
