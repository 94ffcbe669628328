#!/bin/sh
# A stand-in for graspd that crashes: the study must record a row with the signal, not stop.
kill -SEGV $$
