/* Active lists of the valence coder: cyclic sequences of vertex occurrences.
 *
 * Each list is a splay tree over its nodes in sequence order (the cyclic list cut
 * at an arbitrary place), so the position of a node and the node at a position are
 * found in amortized O(log n), and lists are cut and joined in the same time: no
 * operation of the coder walks along a list, whatever the stream says. Beside the
 * tree, every node keeps its cyclic neighbours (nx, pv) for O(1) steps.
 *
 * A node holds a payload: the vertex it is an occurrence of and its free count
 * (edges of the vertex in this occurrence's gap not yet conquered). Node 0 is nil. */
#ifndef ML_CONN_ALIST_H
#define ML_CONN_ALIST_H

#include <stdint.h>
#include "meshlift.h"

typedef struct ml_alist {
    uint32_t *l, *r, *p, *sz;  /* splay tree */
    uint32_t *nx, *pv;         /* cyclic neighbours */
    uint32_t *vtx, *fr;        /* payload: vertex, free count */
    uint32_t *aux;             /* payload for the encoder (its out-gate half-edge) */
    uint32_t *lid;             /* encoder: the list a root node stands for */
    uint32_t count, cap;
    int with_aux;
    const ml_allocator *a;
} ml_alist;

int ml_alist_init(ml_alist *s, const ml_allocator *a, uint32_t cap, int with_aux);
void ml_alist_free(ml_alist *s);
/* A new single-node list (its own tree and cycle); 0 when out of memory. */
uint32_t ml_alist_new(ml_alist *s, uint32_t vtx, uint32_t fr);

/* Position of x in its tree's sequence; x becomes the root. */
uint32_t ml_alist_rank(ml_alist *s, uint32_t x);
/* The node at position k (< size) of the tree rooted at root; it becomes the root. */
uint32_t ml_alist_select(ml_alist *s, uint32_t root, uint32_t k);
/* Inserts the single node y right after x (in the tree and the cycle); returns the root. */
uint32_t ml_alist_insert_after(ml_alist *s, uint32_t x, uint32_t y);
/* Removes x from its tree and cycle; returns the root of what remains (0 if empty). */
uint32_t ml_alist_remove(ml_alist *s, uint32_t x);
/* Rotates x's sequence so that x comes first; returns the root (x). */
uint32_t ml_alist_to_front(ml_alist *s, uint32_t x);
/* Cuts x's sequence before x: *left gets the part before (0 if none); returns the
 * root of the part from x on (x). The cyclic links are not touched. */
uint32_t ml_alist_cut_before(ml_alist *s, uint32_t x, uint32_t *left);
/* Concatenates two trees' sequences (either may be 0); returns the root. The cyclic
 * links are not touched. */
uint32_t ml_alist_join(ml_alist *s, uint32_t a, uint32_t b);
/* The root of x's tree (walking up; for the encoder, followed by a splay of x). */
uint32_t ml_alist_root(const ml_alist *s, uint32_t x);

static inline uint32_t ml_alist_size(const ml_alist *s, uint32_t root) { return s->sz[root]; }

#endif
