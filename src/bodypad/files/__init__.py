"""Everything a person or bodypad writes to disk, one module per format."""
