"""Sweeps over design families: plans, chunked batched runs, failures as data, resumable files.

`config` parses the [sweep] table, `plan` turns it into a design table, `validate` checks designs
before solving, `chunks` solves one fixed-size chunk with one compiled function, `storage` holds
results (in memory or in a netCDF file written atomically after each chunk), `identity` hashes
what a result file depends on, `run` drives them, `cli` is the `jaxhaul sweep` command.
"""
