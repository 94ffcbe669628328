#!/bin/sh
# A stand-in for graspd that never finishes: the study must kill it after its timeout.
exec sleep 600
