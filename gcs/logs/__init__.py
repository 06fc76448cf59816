"""Flight logs: tlog reading and writing (`tlog`), MCAP export for Foxglove (`mcap_export`)."""
