# ${NAME}: the controller as a static library. make (the library), make bench (the cost per
# call), make clean. CC and CFLAGS can be overridden: make CC=clang CFLAGS="-O3".
CC ?= cc
CFLAGS ?= -std=c99 -Wall -Wextra -O2

all: lib${NAME}.a

${NAME}.o: ${NAME}.c ${NAME}.h
	$$(CC) $$(CFLAGS) -c ${NAME}.c -o ${NAME}.o

lib${NAME}.a: ${NAME}.o
	$$(AR) rcs $$@ ${NAME}.o

bench: bench.c lib${NAME}.a
	$$(CC) $$(CFLAGS) bench.c lib${NAME}.a -lm -o ${NAME}_bench
	./${NAME}_bench

clean:
	rm -f ${NAME}.o lib${NAME}.a ${NAME}_bench

.PHONY: all bench clean
