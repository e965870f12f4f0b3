"""What goes out: Markdown reports, figures and their style, and the writing of output files
and folders (atomic files, folders with a manifest of what carbody wrote)."""
