"""Reports and comparisons of finished runs and studies: figures, HTML, energetics side by side."""
