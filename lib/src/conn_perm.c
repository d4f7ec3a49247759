#include "conn_perm.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "conn_bitio.h"
#include "memory.h"
#include "mesh_adjacency.h"

#if defined(__SSE2__) && defined(__GNUC__) && !defined(ML_PERM_PLAIN)
#include <emmintrin.h>
#define PM_SSE2 1
#endif

#define EGP 24
#define NONE 0xFFFFFFFFu

/* Version 4's recent-vertex cache: the vertices of the last output triangles that
 * still have unused triangles, most recent first, at most PM_CACHE. The near list
 * looks at the corners of the last PM_REC triangles (real meshes often list
 * triangles along several rows of vertex indices at once: a triangle's vertex is
 * then one or two above a vertex of a recent triangle). */
#define PM_CACHE_BITS 6
#define PM_CACHE (1u << PM_CACHE_BITS)
#define PM_REC 4
/* Version 7's vertex lists: the walk's recent list takes the unvisited neighbours
 * of the 16 vertices before the previous one; the rank model's near list the
 * original indices one away from those of the earlier coded neighbours. Both hold
 * at most PM_CACHE vertices. */
#define PM_WALK_BACK 17

/* ------------------------------------------------------------------ Fenwick tree
 * over n positions holding 0 or 1 (all 1 at first): counts below a position and
 * the position of the k-th 1, both O(log n). */
typedef struct fen { uint32_t *t; uint32_t n, top; } fen;

static int fen_init(fen *f, uint32_t n, const ml_allocator *a)
{
    uint32_t i;
    f->n = n;
    f->t = (uint32_t *)ml_alloc_array(a, (size_t)n + 1, sizeof(uint32_t));
    if (!f->t) return 0;
    f->t[0] = 0;
    for (i = 1; i <= n; i++) f->t[i] = i & (0u - i);
    f->top = 1;
    while (f->top <= n / 2) f->top *= 2;
    return 1;
}

static void fen_clear(fen *f, uint32_t i)
{
    uint32_t x;
    for (x = i + 1; x <= f->n; x += x & (0u - x)) f->t[x]--;
}

/* ones in [0, i) */
static uint32_t fen_prefix(const fen *f, uint32_t i)
{
    uint32_t s = 0;
    while (i) { s += f->t[i]; i &= i - 1; }
    return s;
}

/* position of the k-th one (0-based; k below the total) */
static uint32_t fen_select(const fen *f, uint32_t k)
{
    uint32_t pos = 0, step;
    for (step = f->top; step; step >>= 1)
        if (pos + step <= f->n && f->t[pos + step] <= k) { pos += step; k -= f->t[pos]; }
    return pos;
}

/* ------------------------------------------------------------------ models */

typedef struct pm_model {
    ml_abit vmodel;                /* 0: walk, 1: rank differences */
    ml_abit isn[4];                /* walk: the next vertex is a neighbour */
    ml_abit idx[8][EGP];           /* ... which one, by the count of candidates */
    ml_abit vz, vs, vm[EGP];       /* vertex rank difference */
    ml_abit whit, wpre[PM_CACHE_BITS + 1], wsuf[PM_CACHE_BITS + 1][PM_CACHE];  /* version 7: a vertex of the
                                   * walk's recent list or the ranks' near list, its position */
    ml_abit adj[4];                /* triangle: neighbour of the previous one (ctx: previous edge) */
    ml_abit e2[4], e1[4];          /* ... across which edge */
    ml_abit r0[3], r2[3];          /* ... with which corner first (ctx: edge) */
    ml_abit next_new;              /* first corner = the last new vertex + 1 */
    ml_abit tz, ts, tm[EGP];       /* first corner difference */
    ml_abit ci[6][EGP];            /* rank among the first corner's unused triangles */
    /* version 4: the recent-vertex cache (after the neighbour path fails) */
    ml_abit chit[4];               /* a vertex in the candidate list (ctx: previous path) */
    ml_abit cpre[PM_CACHE_BITS + 1];               /* its position: Exp-Golomb prefix */
    ml_abit csuf[PM_CACHE_BITS + 1][PM_CACHE];     /* ... suffix, by length and node */
    ml_abit nhit[4];               /* else a vertex in the near list (ctx: previous path) */
    ml_abit npre[PM_CACHE_BITS + 1], nsuf[PM_CACHE_BITS + 1][PM_CACHE];  /* its position */
    ml_abit succ;                  /* version 7: next_new's triangle is its slot towards next_new + 1 */
    ml_abit cslot[4][6][EGP];      /* rank among the anchor's unused triangles (ctx: kind) */
    ml_abit cr0[4][4][3], cr2[4][4][3];  /* which corner comes first (0: the anchor; ctx: kind, seen, and
                                          * from version 7 the anchor's rank among the corners) */
} pm_model;

static void pm_init(pm_model *m) { ml_abit_init((ml_abit *)(void *)m, sizeof(*m) / sizeof(ml_abit)); }

/* v in [lo, hi] with lo <= 0: a zero flag (when 0 and another value are possible),
 * a sign (when both signs are), then |v| - 1 in Exp-Golomb, bounded. */
static int64_t code_signed(ml_bitio *io, ml_abit *z, ml_abit *s, ml_abit *m, int64_t v, int64_t lo, int64_t hi)
{
    int can_zero = hi >= 0, can_neg = lo < 0, can_pos = hi > 0, neg;
    int64_t max;
    uint32_t mag;
    if (can_zero) {
        if (!can_neg && !can_pos) return 0;
        if (!ml_bio_abit(io, z, v != 0)) return 0;
    }
    if (!can_neg && !can_pos) { io->bad = 1; return 0; }
    neg = can_neg && can_pos ? ml_bio_abit(io, s, v < 0) : can_neg;
    max = neg ? -lo - 1 : hi - 1;
    mag = ml_bio_eg(io, m, EGP, (uint32_t)((v < 0 ? -v : v) - 1), (uint32_t)max);
    return neg ? -(int64_t)mag - 1 : (int64_t)mag + 1;
}

static uint32_t code_pos(ml_bitio *io, ml_abit *pre, ml_abit (*suf)[PM_CACHE], uint32_t v, uint32_t max, int enc);

/* ------------------------------------------------------------------ vertices */

typedef struct pm_vert {
    uint32_t V, T;
    const uint32_t *dtri;  /* the decoded triangles (for the neighbour lists) */
    const ml_allocator *a;
    uint32_t *as, *adj;    /* neighbours of each traversal vertex, ascending (model 0
                            * only: built when the walk is coded, vert_neighbours) */
    uint32_t *cand;        /* scratch: one vertex's unvisited neighbours */
    uint8_t *visited;
    uint32_t *stamp;       /* V: version 7's lists, stamped with tick per list built (unique entries) */
    uint32_t tick;
    uint8_t *used;         /* V: the rank model's original indices given so far */
    ml_adjacency earlier;  /* each vertex's neighbours below it: the walk's lists and
                            * version 7's ranks come from them, and the geometry's
                            * prediction reads the same (the decoder keeps them,
                            * ml_perm_decode) */
    int have_earlier;
    uint32_t version;
    int broken;            /* encoder only: ML_PERM_BREAK_WALK or _RANKS, -1 once done, else 0 */
    fen F;
} pm_vert;

static void vert_free(pm_vert *v, const ml_allocator *a)
{
    ml_free(a, v->as); ml_free(a, v->adj); ml_free(a, v->cand); ml_free(a, v->visited); ml_free(a, v->F.t);
    ml_free(a, v->stamp); ml_free(a, v->used);
    if (v->have_earlier) ml_adjacency_free(&v->earlier, a);
    v->have_earlier = 0;
}

/* What both vertex models need: the tree of unused ranks. */
static ml_status vert_init(pm_vert *v, uint32_t V, uint32_t T, const uint32_t *dtri, uint32_t version,
                           const ml_allocator *a)
{
    memset(v, 0, sizeof(*v));
    v->version = version;
    v->V = V;
    v->T = T;
    v->dtri = dtri;
    v->a = a;
    return fen_init(&v->F, V, a) ? ML_OK : ML_ERR_OUT_OF_MEMORY;
}

/* The earlier-neighbour lists of the decoded triangles (ml_adjacency: each vertex's
 * neighbours below it, ascending, each once), built once: the walk's and the ranks'
 * lists come from them, and the decoder's prediction takes them over
 * (ml_perm_decode). */
static ml_status vert_earlier_lists(pm_vert *v)
{
    if (!v->have_earlier) {
        if (!ml_adjacency_build(&v->earlier, v->a, v->V, v->dtri, v->T)) return ML_ERR_OUT_OF_MEMORY;
        v->have_earlier = 1;
    }
    return ML_OK;
}

/* The walk's neighbours of every vertex, ascending, without repeats (once; a
 * stream whose vertices are coded by ranks never needs them): a vertex's earlier
 * neighbours, then its later ones, which the earlier lists give transposed (w,
 * taken in ascending order, is appended to the list of each u below it). One pass
 * over the edges, each once, instead of two over the corners' edges both ways with
 * their repeats (building the lists was a fifth of a walk stream's setup). */
static ml_status vert_neighbours(pm_vert *v)
{
    const ml_allocator *a = v->a;
    const uint32_t V = v->V;
    const ml_adjacency *E;
    uint32_t w, k, maxdeg = 0, *pos;
    ml_status st;
    if (v->as) return ML_OK;
    if ((st = vert_earlier_lists(v)) != ML_OK) return st;
    E = &v->earlier;
    v->as = (uint32_t *)ml_alloc_array(a, (size_t)V + 1, sizeof(uint32_t));
    v->adj = (uint32_t *)ml_alloc_array(a, 2 * (size_t)E->start[V] + 1, sizeof(uint32_t));
    v->visited = (uint8_t *)ml_alloc_zeroed(a, V, 1);
    pos = (uint32_t *)ml_alloc_zeroed(a, (size_t)V + 1, sizeof(uint32_t));
    if (!v->as || !v->adj || !v->visited || !pos) {
        ml_free(a, pos);
        return ML_ERR_OUT_OF_MEMORY;
    }
    /* pos[u]: u's later neighbours, counted; then where the next one goes */
    for (k = 0; k < E->start[V]; k++) pos[E->earlier[k]]++;
    v->as[0] = 0;
    for (w = 0; w < V; w++) {
        const uint32_t ne = E->start[w + 1] - E->start[w], deg = ne + pos[w];
        v->as[w + 1] = v->as[w] + deg;
        if (deg > maxdeg) maxdeg = deg;
        memcpy(v->adj + v->as[w], E->earlier + E->start[w], (size_t)ne * sizeof(uint32_t));
        pos[w] = v->as[w] + ne;
    }
    for (w = 0; w < V; w++)
        for (k = E->start[w]; k < E->start[w + 1]; k++) v->adj[pos[E->earlier[k]]++] = w;
    ml_free(a, pos);
    v->cand = (uint32_t *)ml_alloc_array(a, (size_t)maxdeg + 1, sizeof(uint32_t));
    return v->cand ? ML_OK : ML_ERR_OUT_OF_MEMORY;
}

/* Version 7's marks: the lists' stamps, and for the ranks the indices given (older
 * versions have no lists, and need neither). */
static ml_status vert_marks(pm_vert *v, int ranks)
{
    if (v->version < 7) return ML_OK;
    if (!v->stamp) v->stamp = (uint32_t *)ml_alloc_zeroed(v->a, v->V, sizeof(uint32_t));
    if (ranks && !v->used) v->used = (uint8_t *)ml_alloc_zeroed(v->a, v->V, 1);
    return v->stamp && (!ranks || v->used) ? ML_OK : ML_ERR_OUT_OF_MEMORY;
}

static void vert_reset(pm_vert *v)
{
    uint32_t i;
    if (v->visited) memset(v->visited, 0, v->V);
    if (v->stamp) memset(v->stamp, 0, (size_t)v->V * sizeof(uint32_t));
    v->tick = 0;
    if (v->used) memset(v->used, 0, v->V);
    for (i = 1; i <= v->V; i++) v->F.t[i] = i & (0u - i);
}

/* Position of x in list (n entries), or NONE. */
static uint32_t list_pos(const uint32_t *list, uint32_t n, uint32_t x)
{
    uint32_t j;
    for (j = 0; j < n; j++)
        if (list[j] == x) return j;
    return NONE;
}

/* Version 7, the walk's recent list for output index i (i > 1): the unvisited
 * neighbours of Q[i - 2], Q[i - 3], ..., Q[i - PM_WALK_BACK] in turn (each
 * ascending), each once, its first `limit` (at most PM_CACHE) entries. The decoder
 * builds the first entry, reads the position, then builds up to it. Every Q[j] is
 * in the window of at most 16 lists, each built at most twice, so they cost
 * O(32 x the edges) in all, whatever the degrees. */
static uint32_t walk_recent(pm_vert *v, const uint32_t *Q, uint32_t i, uint32_t *R, uint32_t limit)
{
    uint32_t n = 0, back, k;
    for (back = 2; back <= PM_WALK_BACK && back <= i && n < limit; back++) {
        const uint32_t w = Q[i - back];
        for (k = v->as[w]; k < v->as[w + 1] && n < limit; k++) {
            const uint32_t x = v->adj[k];
            if (v->visited[x] || v->stamp[x] == v->tick) continue;
            v->stamp[x] = v->tick;
            R[n++] = x;
        }
    }
    return n;
}

/* Version 7, the rank model's near list for coded vertex t (with a neighbour below
 * it): for its neighbours u below t, from the largest down, the original indices
 * P[u] + 1 and P[u] - 1 in turn, inside 0 .. V-1, not given yet, each once, its
 * first `limit` (at most PM_CACHE) entries. */
static uint32_t rank_near(pm_vert *v, const uint32_t *P, uint32_t t, uint32_t *N, uint32_t limit)
{
    const uint32_t *list = v->earlier.earlier;   /* ascending, each once */
    uint32_t n = 0, k = v->earlier.start[t + 1], d;
    while (k-- > v->earlier.start[t] && n < limit) {
        const uint32_t u = list[k];
        for (d = 0; d < 2 && n < limit; d++) {
            const uint32_t w = d == 0 ? P[u] + 1 : P[u] - 1;   /* P[u] - 1 wraps to 2^32 - 1 for 0 */
            if (w >= v->V || v->used[w] || v->stamp[w] == v->tick) continue;
            v->stamp[w] = v->tick;
            N[n++] = w;
        }
    }
    return n;
}

/* One of version 7's lists: the walk's for output index `at` (order: Q) or the
 * ranks' for coded vertex `at` (order: P). */
typedef struct pm_list { pm_vert *v; const uint32_t *order; uint32_t at; int walk; } pm_list;

static uint32_t list_build(const pm_list *l, uint32_t *out, uint32_t limit)
{
    pm_vert *v = l->v;
    if (++v->tick == 0) {   /* (after 2^32 lists: the stamps start again) */
        memset(v->stamp, 0, (size_t)v->V * sizeof(uint32_t));
        v->tick = 1;
    }
    return l->walk ? walk_recent(v, l->order, l->at, out, limit) : rank_near(v, l->order, l->at, out, limit);
}

/* Version 7's list step: for a list that is not empty, a flag (the vertex is in the
 * list), then its position as one of 0 .. PM_CACHE - 1: the list's length is not
 * needed first, so the decoder builds the list's first entry, reads the flag and
 * the position, then the list up to it (most of a list is never read). `want`:
 * the encoder's vertex. Returns the listed vertex, or NONE when the flag says no or
 * on bad (a position past the list's end). For tools/mkinvalid the encoder with
 * v->broken ML_PERM_BREAK_WALK (or _RANKS, the list's kind) codes the position one
 * past the list's end instead, sets bad and marks the break done (-1). */
static uint32_t list_step(ml_bitio *io, pm_model *m, const pm_list *l, int enc, uint32_t want)
{
    uint32_t list[PM_CACHE], n, hit = NONE, j;
    int broken = enc && l->v->broken == (l->walk ? ML_PERM_BREAK_WALK : ML_PERM_BREAK_RANKS);
    n = list_build(l, list, enc ? PM_CACHE : 1);
    if (n == 0) return NONE;   /* an empty list codes nothing */
    if (enc) {
        hit = list_pos(list, n, want);
        if (broken && n == PM_CACHE) broken = 0;
    }
    if (!ml_bio_abit(io, &m->whit, broken || hit != NONE)) return NONE;
    j = code_pos(io, m->wpre, m->wsuf, broken ? n : hit, PM_CACHE - 1, enc);
    if (broken) {
        l->v->broken = -1;
        io->bad = 1;
        return NONE;
    }
    if (!enc && !io->bad && list_build(l, list, j + 1) <= j) io->bad = 1;
    return io->bad ? NONE : list[j];
}

/* Model 0, the walk: original index i = 0, 1, ... gets traversal vertex Q[i]:
 * one of the unvisited neighbours of Q[i - 1] (by rank among them, ascending), or
 * (version 7) a vertex of the recent list, or a jump by rank among all unvisited
 * vertices relative to Q[i - 1]. */
static ml_status code_walk(ml_bitio *io, pm_model *m, pm_vert *v, uint32_t *Q, int enc)
{
    const uint32_t V = v->V;
    uint32_t i;
    for (i = 0; i < V; i++) {
        uint32_t q = enc ? Q[i] : 0, ref = 0, r, c = 0, k;
        int64_t d;
        if (i > 0) {
            uint32_t u = Q[i - 1];
            /* every neighbour written, counted when unvisited: no branch on the
             * visited flag (unpredictable; its mispredictions were a fifth of the
             * walk's decode) */
            for (k = v->as[u]; k < v->as[u + 1]; k++) {
                const uint32_t x = v->adj[k];
                v->cand[c] = x;
                c += (uint32_t)!v->visited[x];
            }
            if (c) {
                uint32_t hit = NONE, j;
                if (enc)
                    for (j = 0; j < c; j++) if (v->cand[j] == q) hit = j;
                if (ml_bio_abit(io, &m->isn[c < 4 ? c - 1 : 3], hit != NONE)) {
                    j = ml_bio_eg(io, m->idx[c < 8 ? c - 1 : 7], EGP, hit, c - 1);
                    if (io->bad) return ML_ERR_CORRUPT;
                    q = v->cand[j];
                    goto take;
                }
            }
            if (v->version >= 7 && i > 1) {
                const pm_list l = { v, Q, i, 1 };
                const uint32_t x = list_step(io, m, &l, enc, q);
                if (io->bad) return ML_ERR_CORRUPT;
                if (x != NONE) { q = x; goto take; }
            }
            ref = fen_prefix(&v->F, u);
        }
        r = enc ? fen_prefix(&v->F, q) : 0;
        d = code_signed(io, &m->vz, &m->vs, m->vm, (int64_t)r - ref, -(int64_t)ref, (int64_t)(V - i) - 1 - ref);
        if (io->bad) return ML_ERR_CORRUPT;
        q = fen_select(&v->F, (uint32_t)((int64_t)ref + d));
    take:
        if (io->bad) return ML_ERR_CORRUPT;
        v->visited[q] = 1;
        fen_clear(&v->F, q);
        Q[i] = q;
    }
    return ML_OK;
}

/* Model 1: traversal vertex t = 0, 1, ... gets original index P[t]: (version 7)
 * an index of the near list, or by rank among the unused indices relative to
 * P[t - 1] (0 for the first). */
static ml_status code_ranks(ml_bitio *io, pm_model *m, pm_vert *v, uint32_t *P, int enc)
{
    const uint32_t V = v->V;
    uint32_t t, prev = 0;
    for (t = 0; t < V; t++) {
        uint32_t ref, r, p;
        int64_t d;
        if (v->version >= 7 && v->earlier.start[t + 1] > v->earlier.start[t]) {
            const pm_list l = { v, P, t, 0 };
            const uint32_t x = list_step(io, m, &l, enc, P[t]);
            if (io->bad) return ML_ERR_CORRUPT;
            if (x != NONE) { p = x; goto take; }
        }
        ref = fen_prefix(&v->F, prev);
        r = enc ? fen_prefix(&v->F, P[t]) : 0;
        d = code_signed(io, &m->vz, &m->vs, m->vm, (int64_t)r - ref, -(int64_t)ref,
                                (int64_t)(V - t) - 1 - ref);
        if (io->bad) return ML_ERR_CORRUPT;
        p = fen_select(&v->F, (uint32_t)((int64_t)ref + d));
    take:
        fen_clear(&v->F, p);
        if (v->used) v->used[p] = 1;   /* (version 7 only)*/
        P[t] = prev = p;
    }
    return ML_OK;
}

/* The vertex part with model `model` (coded first). P: traversal -> original;
 * Q: scratch (original -> traversal). */
static ml_status code_vertices(ml_bitio *io, pm_model *m, pm_vert *v, int model, uint32_t *P, uint32_t *Q, int enc)
{
    uint32_t i;
    ml_status st;
    model = ml_bio_abit(io, &m->vmodel, model);
    if (io->bad) return ML_ERR_CORRUPT;
    /* the ranks of versions 1 to 6 need no neighbours, version 7's the earlier ones */
    if (model == 1) {
        if (v->version >= 7 && ((st = vert_earlier_lists(v)) != ML_OK || (st = vert_marks(v, 1)) != ML_OK)) return st;
        return code_ranks(io, m, v, P, enc);
    }
    if ((st = vert_neighbours(v)) != ML_OK || (st = vert_marks(v, 0)) != ML_OK) return st;
    if (enc)
        for (i = 0; i < v->V; i++) Q[P[i]] = i;
    if ((st = code_walk(io, m, v, Q, enc)) != ML_OK) return st;
    for (i = 0; i < v->V; i++) P[Q[i]] = i;
    return ML_OK;
}

/* ------------------------------------------------------------------ triangles */

typedef struct pm_tri {
    uint32_t V, T;
    uint32_t *E;           /* 3T: the decoded triangles in original numbering */
    uint32_t *start;       /* V + 1: slots by first corner */
    uint32_t *snext;       /* 3T: the corner after the slot's */
    uint32_t *skc;         /* 3T: 3k + c, triangle k from its corner c */
    uint32_t *slot_of;     /* 3T: slot of 3k + c */
    uint8_t *used, *seen;
    uint32_t *mark;        /* V: version 4's near list, stamped per triangle */
    uint32_t *left;        /* V: unused slots per vertex */
    uint8_t *incache;      /* V: 1 while the vertex is in cache[] */
    fen G;                 /* unused slots; kept for the slots of vertices with more
                            * than PM_SCAN_SLOTS only (the others are scanned) */
    uint32_t cache[PM_CACHE + 8], fill;  /* version 4: recent vertices with unused slots
                                          * (8 more: cache_find reads 8 at a time) */
    uint32_t rec[3 * PM_REC], nrec;  /* version 4: the corners of the last triangles */
    int broken;            /* encoder only: ML_PERM_BREAK_*, -1 once done, else 0 */
    uint32_t version;
} pm_tri;

static void tri_free(pm_tri *t, const ml_allocator *a)
{
    ml_free(a, t->E); ml_free(a, t->start); ml_free(a, t->snext); ml_free(a, t->skc);
    ml_free(a, t->slot_of); ml_free(a, t->used); ml_free(a, t->seen); ml_free(a, t->mark); ml_free(a, t->left); ml_free(a, t->G.t);
    ml_free(a, t->incache);
}

/* Vertices with at most this many slots (nearly all) find their unused slots by a
 * scan of their own; the Fenwick tree, which bounds the work on a hostile vertex
 * with millions of slots, is kept for the others only. */
#define PM_SCAN_SLOTS 32

/* Every corner of every triangle is a slot; slots are grouped by their vertex and
 * ordered by (next corner's vertex, 3k + c): two stable counting passes over the
 * corners in order of 3k + c, by the next corner, then by the vertex (no sort: its
 * comparisons mispredicted; linear time whatever the valences). */
static ml_status tri_init(pm_tri *t, uint32_t V, uint32_t T, const uint32_t *dtri, const uint32_t *P, int enc,
                          const ml_allocator *a)
{
    const uint32_t H = 3 * T;
    uint32_t i, v;
    uint32_t *pos, *by_next;
    int big = 0;
    memset(t, 0, sizeof(*t));
    t->V = V; t->T = T;
    t->E = (uint32_t *)ml_alloc_array(a, H, sizeof(uint32_t));
    t->start = (uint32_t *)ml_alloc_zeroed(a, (size_t)V + 1, sizeof(uint32_t));
    t->snext = (uint32_t *)ml_alloc_array(a, H, sizeof(uint32_t));
    t->skc = (uint32_t *)ml_alloc_array(a, H, sizeof(uint32_t));
    t->used = (uint8_t *)ml_alloc_zeroed(a, T, 1);
    t->seen = (uint8_t *)ml_alloc_zeroed(a, V, 1);
    t->mark = (uint32_t *)ml_alloc_zeroed(a, V, sizeof(uint32_t));
    t->left = (uint32_t *)ml_alloc_array(a, V, sizeof(uint32_t));
    t->incache = (uint8_t *)ml_alloc_zeroed(a, V, 1);
    pos = (uint32_t *)ml_alloc_zeroed(a, (size_t)V + 1, sizeof(uint32_t));
    by_next = (uint32_t *)ml_alloc_array(a, H, sizeof(uint32_t));
    if (!t->E || !t->start || !t->snext || !t->skc || !t->used || !t->seen || !t->mark || !t->left ||
        !t->incache || !pos || !by_next) {
        ml_free(a, pos);
        ml_free(a, by_next);
        return ML_ERR_OUT_OF_MEMORY;
    }
    for (i = 0; i < H; i++) t->E[i] = P[dtri[i]];
    /* the tree of unused slots and each corner's slot serve only vertices of more
     * than PM_SCAN_SLOTS slots in the decoder (the encoder also finds its slots by
     * slot_of): 24 bytes a triangle left out of nearly every stream's setup */
    for (i = 0; i < H; i++) t->start[t->E[i] + 1]++;   /* each vertex's slots (pass 2 below) */
    for (v = 0; v < V && !big; v++) big = t->start[v + 1] > PM_SCAN_SLOTS;
    if (enc || big) t->slot_of = (uint32_t *)ml_alloc_array(a, H, sizeof(uint32_t));
    if (((enc || big) && !t->slot_of) || (big && !fen_init(&t->G, H, a))) {
        ml_free(a, pos);
        ml_free(a, by_next);
        return ML_ERR_OUT_OF_MEMORY;
    }
    /* pass 1: corners 3k + c by the vertex of the next corner, ascending */
    for (i = 0; i < H; i++) pos[t->E[i - i % 3 + (i % 3 + 1) % 3] + 1]++;
    for (v = 0; v < V; v++) pos[v + 1] += pos[v];
    for (i = 0; i < H; i++) by_next[pos[t->E[i - i % 3 + (i % 3 + 1) % 3]]++] = i;
    /* pass 2: by the corner's own vertex, keeping pass 1's order within each (the
     * counts are in start already) */
    for (v = 0; v < V; v++) t->start[v + 1] += t->start[v];
    memcpy(pos, t->start, ((size_t)V + 1) * sizeof(uint32_t));
    for (i = 0; i < H; i++) {
        const uint32_t kc = by_next[i], s = pos[t->E[kc]]++;
        t->skc[s] = kc;
        t->snext[s] = t->E[kc - kc % 3 + (kc % 3 + 1) % 3];
        if (t->slot_of) t->slot_of[kc] = s;
    }
    for (v = 0; v < V; v++) t->left[v] = t->start[v + 1] - t->start[v];
    ml_free(a, pos);
    ml_free(a, by_next);
    return ML_OK;
}


/* The first slot of vertex y whose next corner is x, or NONE. The slots are sorted
 * by next corner: for a vertex of a few slots that is its first slot plus the
 * count of those below x, counted without a branch (a binary search over six
 * slots mispredicts about every other step, three searches a triangle); a search
 * for the others. */
static uint32_t find_slot(const pm_tri *t, uint32_t y, uint32_t x)
{
    uint32_t lo = t->start[y], hi = t->start[y + 1];
    if (hi - lo <= PM_SCAN_SLOTS) {
        uint32_t s, below = 0;
        for (s = lo; s < hi; s++) below += (uint32_t)(t->snext[s] < x);
        lo += below;
    } else {
        while (lo < hi) {
            uint32_t mid = lo + (hi - lo) / 2;
            if (t->snext[mid] < x) lo = mid + 1; else hi = mid;
        }
    }
    return lo < t->start[y + 1] && t->snext[lo] == x ? lo : NONE;
}

static int big_vertex(const pm_tri *t, uint32_t a) { return t->start[a + 1] - t->start[a] > PM_SCAN_SLOTS; }
static int slot_unused(const pm_tri *t, uint32_t s) { return !t->used[t->skc[s] / 3]; }

/* Rank of the slot of vertex a in triangle ki (encoder) among a's unused slots,
 * coded with contexts ctx by the count; returns the slot's 3k + c. NONE: invalid. */
static uint32_t code_slot(ml_bitio *io, ml_abit (*ctx)[EGP], pm_tri *t, uint32_t a, uint32_t ki, int enc)
{
    const uint32_t s0 = t->start[a], big = big_vertex(t, a);
    /* with the tree: a's first unused slot's rank among all the tree's ones (those of
     * smaller vertices are never cleared, which shifts every rank of a alike) */
    const uint32_t base = big ? fen_prefix(&t->G, s0) : 0, cnt = t->left[a];
    uint32_t jj = 0, c, s;
    if (cnt == 0) return NONE;
    if (enc) {
        for (c = 0; c < 3 && t->E[3 * ki + c] != a; c++) {}
        if (c == 3) return NONE;
        if (big) jj = fen_prefix(&t->G, t->slot_of[3 * ki + c]) - base;
        else
            for (s = s0; s < t->slot_of[3 * ki + c]; s++) jj += slot_unused(t, s);
    }
    jj = ml_bio_eg(io, ctx[cnt < 6 ? cnt - 1 : 5], EGP, jj, cnt - 1);
    if (io->bad) return NONE;
    if (big) return t->skc[fen_select(&t->G, base + jj)];
    for (s = s0;; s++)   /* jj < cnt: a's unused slot jj exists */
        if (slot_unused(t, s) && jj-- == 0) return t->skc[s];
}

/* Which corner of triangle k (entered at corner c) comes first: 0 (c), 1 or 2
 * after it; r0, r2 the two contexts. */
static uint32_t code_rotation(ml_bitio *io, ml_abit *r0, ml_abit *r2, const pm_tri *t, uint32_t kc,
                              const uint32_t *first)
{
    uint32_t rot = 0, k = kc / 3, c = kc % 3;
    if (first)
        while (rot < 3 && t->E[3 * k + (c + rot) % 3] != *first) rot++;
    if (rot == 3) return NONE;
    if (!ml_bio_abit(io, r0, rot != 0)) return 3 * k + c;
    rot = ml_bio_abit(io, r2, rot == 2) ? 2 : 1;
    return 3 * k + (c + rot) % 3;
}

/* Position of vertex v in the cache, or NONE. The entries past fill are stale
 * copies of earlier ones, and a vertex in the cache is there once: the first match
 * is the position. With SSE2 eight entries a step (the scalar scan's exit
 * mispredicted: a tenth of the triangles' decode). */
static uint32_t cache_find(const pm_tri *t, uint32_t v)
{
    uint32_t j;
    if (!t->incache[v]) return NONE;
#if defined(PM_SSE2)
    {
        const __m128i key = _mm_set1_epi32((int)v);
        for (j = 0; j < t->fill; j += 8) {
            const __m128i a = _mm_loadu_si128((const __m128i *)(const void *)(t->cache + j));
            const __m128i b = _mm_loadu_si128((const __m128i *)(const void *)(t->cache + j + 4));
            const unsigned m = (unsigned)_mm_movemask_ps(_mm_castsi128_ps(_mm_cmpeq_epi32(a, key))) |
                               ((unsigned)_mm_movemask_ps(_mm_castsi128_ps(_mm_cmpeq_epi32(b, key))) << 4);
            if (m) {
                const uint32_t p = j + (uint32_t)__builtin_ctz(m);
                return p < t->fill ? p : NONE;
            }
        }
    }
#else
    for (j = 0; j < t->fill; j++)
        if (t->cache[j] == v) return j;
#endif
    return NONE;
}

/* After output triangle o: its vertices move to the front of the cache, the first
 * corner foremost; a vertex without unused slots leaves it. A vertex already in the
 * cache and staying moves by one shift of the entries before it (most sit near the
 * front), not by a removal and an insertion that each shift the whole list. */
static void cache_update(pm_tri *t, const uint32_t o[3])
{
    int j;
    for (j = 2; j >= 0; j--) {
        const uint32_t v = o[j], p = cache_find(t, v);
        if (p != NONE && t->left[v] != 0) {
            memmove(t->cache + 1, t->cache, p * sizeof(uint32_t));
            t->cache[0] = v;
            continue;
        }
        if (p != NONE) {
            memmove(t->cache + p, t->cache + p + 1, (t->fill - p - 1) * sizeof(uint32_t));
            t->fill--;
            t->incache[v] = 0;
        }
        if (t->left[v] == 0) continue;
        if (t->fill == PM_CACHE) t->incache[t->cache[--t->fill]] = 0;
        memmove(t->cache + 1, t->cache, t->fill * sizeof(uint32_t));
        t->cache[0] = v;
        t->incache[v] = 1;
        t->fill++;
    }
}

/* v in [0, max], max <= PM_CACHE: Exp-Golomb of order 0 whose prefix stops at the
 * longest length max allows and whose suffix bits are adaptive (ctx: length and the
 * bits before). A decoded value above max sets bad. */
static uint32_t code_pos(ml_bitio *io, ml_abit *pre, ml_abit (*suf)[PM_CACHE], uint32_t v, uint32_t max, int enc)
{
    uint32_t k = 0, kmax = 0, kv = 0, node = 1, i;
    while (((max + 1) >> (kmax + 1)) != 0) kmax++;
    if (enc)
        while (((v + 1) >> (kv + 1)) != 0) kv++;
    while (k < kmax && ml_bio_abit(io, &pre[k], k < kv)) k++;
    for (i = k; i > 0; i--) node = 2 * node + (uint32_t)ml_bio_abit(io, &suf[k][node], (int)(((v + 1) >> (i - 1)) & 1));
    if (node - 1 > max) io->bad = 1;
    return node - 1;
}

/* The triangle among anchor vertex u's unused ones and its rotation (contexts by
 * the anchor's kind rctx and which of the other corners were seen). */
static uint32_t code_anchored(ml_bitio *io, pm_model *m, pm_tri *t, uint32_t u, int rctx, const uint32_t *first,
                              uint32_t ki)
{
    uint32_t kc = NONE, k, cc;
    int sctx;
    int rk = 0;
    if (rctx == 0 && t->version >= 7 && u + 1 < t->V) {
        /* next_new's triangle, often the one towards next_new + 1 (meshes whose
         * vertices are numbered as the triangle list first uses them) */
        const uint32_t sl = find_slot(t, u, u + 1);
        if (sl != NONE && slot_unused(t, sl)) {
            if (ml_bio_abit(io, &m->succ, first && t->skc[sl] / 3 == ki)) kc = t->skc[sl];
            if (io->bad) return NONE;
        }
    }
    if (kc == NONE) kc = code_slot(io, m->cslot[rctx], t, u, ki, first != NULL);
    if (kc == NONE) { io->bad = 1; return NONE; }
    k = kc / 3; cc = kc % 3;
    sctx = t->seen[t->E[3 * k + (cc + 1) % 3]] + 2 * t->seen[t->E[3 * k + (cc + 2) % 3]];
    if (t->version >= 7) {
        /* many exporters start each triangle at its smallest (or largest) index */
        const uint32_t x = t->E[3 * k + cc];
        rk = (x > t->E[3 * k + (cc + 1) % 3]) + (x > t->E[3 * k + (cc + 2) % 3]);
    }
    kc = code_rotation(io, &m->cr0[rctx][sctx][rk], &m->cr2[rctx][sctx][rk], t, kc, first);
    if (kc == NONE) io->bad = 1;
    return kc;
}

/* The near list: the vertices w = r + d for the corners r of the last PM_REC
 * triangles (most recent first, corners in order) and d = +1, -1, +2, -2 in turn,
 * each once, inside 0 .. V-1 and with unused slots: at most 12 PM_REC = 48 (the
 * PM_CACHE bound only guards the array). The mark array (stamped with tick) keeps
 * them unique. Returns the count. */
static const int PM_NEAR_D[4] = { 1, -1, 2, -2 };
static uint32_t near_list(pm_tri *t, uint32_t *list, uint32_t tick)
{
    uint32_t j, n = 0;
    int d;
    /* without a branch on "considered" or "has unused slots" (both unpredictable:
     * a third of a stream's permutation decode went to mispredicting them): every
     * candidate is stamped and written, and counts when it is new and has slots */
    for (j = 0; j < t->nrec && n < PM_CACHE; j++)
        for (d = 0; d < 4 && n < PM_CACHE; d++) {
            const int64_t w = (int64_t)t->rec[j] + PM_NEAR_D[d];
            uint32_t fresh;
            if (w < 0 || w >= (int64_t)t->V) continue;
            fresh = (uint32_t)(t->mark[w] != tick) & (uint32_t)(t->left[w] != 0);
            t->mark[w] = tick;
            list[n] = (uint32_t)w;
            n += fresh;
        }
    return n;
}

/* tools/mkinvalid: codes position n in a list of n entries (one past its end, when
 * that has a code: n + 1 not a power of two) and stops the encoder (bad set). */
static int break_here(ml_bitio *io, ml_abit *pre, ml_abit (*suf)[PM_CACHE], int *broken, uint32_t n)
{
    if (((n + 1) & n) == 0) return 0;
    code_pos(io, pre, suf, n, n, 1);
    *broken = -1;
    io->bad = 1;
    return 1;
}

/* The anchor kind of entry j of the candidate list (nn: whether it starts with
 * next_new): 0 next_new, 1 the cache's first entry, 2 a later one (the slot and
 * rotation contexts). */
static int cand_kind(uint32_t nn, uint32_t j) { return nn && j == 0 ? 0 : j == nn ? 1 : 2; }

/* 1 if vertex u is a corner of triangle k */
static int has_corner(const pm_tri *t, uint32_t k, uint32_t u)
{
    return t->E[3 * k] == u || t->E[3 * k + 1] == u || t->E[3 * k + 2] == u;
}

/* Encoder: the lists for output triangle ki (built once: the near list stamps its
 * vertices with the triangle's tick) and the entry that codes it in the fewest bits
 * with the models as they are, of the entries of both lists holding one of its
 * corners (at most three each; ties to the foremost, the candidate list first).
 * The decoder takes any entry, so the choice is the encoder's. */
typedef struct pm_pick {
    uint32_t L[PM_CACHE + 1], N[PM_CACHE];
    uint32_t n, nn, nnear;
    uint32_t pos, jn;      /* the entry of L, or else of N; NONE, NONE: neither list */
    double bits;           /* its cost, HUGE_VAL for neither */
} pm_pick;

/* Encoder: the bits that coding output triangle ki through entry j of the pick's
 * candidate list or, with near, of its near list would take with the models as
 * they are: the flags, the position, the slot and the rotation (code_cached's
 * decisions). */
static double listed_cost(pm_model *m, pm_tri *t, const uint32_t *first, uint32_t ki, int prev_path,
                          const pm_pick *p, int near, uint32_t j)
{
    double bits = 0.0;
    ml_bitio c;
    memset(&c, 0, sizeof(c));
    c.cost = &bits;
    if (!near) {
        ml_bio_abit(&c, &m->chit[prev_path], 1);
        code_pos(&c, m->cpre, m->csuf, j, p->n - 1, 1);
        code_anchored(&c, m, t, p->L[j], cand_kind(p->nn, j), first, ki);
    } else {
        if (p->n > 0) ml_bio_abit(&c, &m->chit[prev_path], 0);
        ml_bio_abit(&c, &m->nhit[prev_path], 1);
        code_pos(&c, m->npre, m->nsuf, j, p->nnear - 1, 1);
        code_anchored(&c, m, t, p->N[j], 3, first, ki);
    }
    return c.bad ? HUGE_VAL : bits;
}

static void pick_listed(pm_pick *p, pm_model *m, pm_tri *t, const uint32_t *first, uint32_t ki, int prev_path,
                        uint32_t next_new, uint32_t tick)
{
    uint32_t j;
    p->nn = next_new < t->V && !t->seen[next_new];
    p->n = p->nn + t->fill;
    if (p->nn) p->L[0] = next_new;
    for (j = 0; j < t->fill; j++) p->L[p->nn + j] = t->cache[j];
    p->nnear = near_list(t, p->N, tick);
    p->pos = p->jn = NONE;
    p->bits = HUGE_VAL;
    for (j = 0; j < p->n; j++) {
        if (has_corner(t, ki, p->L[j])) {
            const double b = listed_cost(m, t, first, ki, prev_path, p, 0, j);
            if (b < p->bits) { p->bits = b; p->pos = j; }
        }
    }
    for (j = 0; j < p->nnear; j++) {
        if (has_corner(t, ki, p->N[j])) {
            const double b = listed_cost(m, t, first, ki, prev_path, p, 1, j);
            if (b < p->bits) { p->bits = b; p->pos = NONE; p->jn = j; }
        }
    }
}

/* Version 4, after the neighbour path: output triangle ki (encoder, with its pick)
 * has a vertex in the candidate list L (next_new when not seen yet, then the
 * cache), or else in the near list. Coded: a flag, the position, then the
 * triangle among that vertex's unused ones and its rotation. Returns 3k + c, NONE
 * when both flags say no, or sets bad. */
static uint32_t code_cached(ml_bitio *io, pm_model *m, pm_tri *t, const uint32_t *first, uint32_t ki,
                            const pm_pick *pick, int prev_path, uint32_t next_new, uint32_t tick, int *path)
{
    const uint32_t nn = next_new < t->V && !t->seen[next_new], n = nn + t->fill;
    uint32_t N[PM_CACHE];
    const uint32_t *near = first ? pick->N : N;
    uint32_t nnear = first ? pick->nnear : 0, pos = first ? pick->pos : NONE, jn = first ? pick->jn : NONE;
    /* (the decoder builds neither list in full: L is next_new, then the cache; the
     * near list only when it needs it) */
    if (n > 0 && ml_bio_abit(io, &m->chit[prev_path], pos != NONE)) {
        if (first && t->broken == ML_PERM_BREAK_CANDIDATE && break_here(io, m->cpre, m->csuf, &t->broken, n)) return NONE;
        pos = code_pos(io, m->cpre, m->csuf, pos, n - 1, first != NULL);
        if (io->bad) return NONE;
        *path = 1;
        return code_anchored(io, m, t, nn && pos == 0 ? next_new : t->cache[pos - nn], cand_kind(nn, pos), first, ki);
    }
    if (!first) nnear = near_list(t, N, tick);
    if (nnear == 0 || !ml_bio_abit(io, &m->nhit[prev_path], jn != NONE)) return NONE;
    if (first && t->broken == ML_PERM_BREAK_NEAR && break_here(io, m->npre, m->nsuf, &t->broken, nnear)) return NONE;
    jn = code_pos(io, m->npre, m->nsuf, jn, nnear - 1, first != NULL);
    if (io->bad) return NONE;
    *path = 3;
    return code_anchored(io, m, t, near[jn], 3, first, ki);
}

/* The neighbour path's edge of the previous triangle (the encoder's: match), by
 * the contexts of the edge before (pe). */
static uint32_t code_edge(ml_bitio *io, pm_model *m, uint32_t pe, uint32_t match)
{
    if (ml_bio_abit(io, &m->e2[pe], match == 2)) return 2;
    return (uint32_t)ml_bio_abit(io, &m->e1[pe], match == 1);
}

/* Encoder: the bits of the neighbour path to output triangle `first` across edge
 * `match` of the previous one (slots s), with the models as they are: the flag,
 * the edge and the rotation. */
static double neighbour_cost(pm_model *m, const pm_tri *t, const uint32_t *first, uint32_t pe, const uint32_t s[3],
                             uint32_t match)
{
    double bits = 0.0;
    ml_bitio c;
    memset(&c, 0, sizeof(c));
    c.cost = &bits;
    ml_bio_abit(&c, &m->adj[pe], 1);
    code_edge(&c, m, pe, match);
    if (code_rotation(&c, &m->r0[match], &m->r2[match], t, t->skc[s[match]], first) == NONE) return HUGE_VAL;
    return bits;
}

/* The original triangle list: each triangle is the unused neighbour of the
 * previous one across its edge e (corners e, e+1), with a rotation; or (version 4)
 * has a vertex in the candidate or the near list; or else is given by its first corner and
 * its rank among that vertex's unused slots. In the encoder, orig is the list and
 * kinv[t] the decoded index of original triangle t; out receives the list either way. */
static ml_status code_triangles(ml_bitio *io, pm_model *m, pm_tri *t, const uint32_t *orig, const uint32_t *kinv,
                                uint32_t *out, uint32_t version)
{
    const uint32_t T = t->T, V = t->V;
    uint32_t i, pc[3] = { 0, 0, 0 }, pe = 3, prev_a = 0, next_new = 0;
    int path = 2;    /* how the previous triangle was found: 0 neighbour, 1 candidate list, 2 else, 3 near list */
    t->version = version;
    t->fill = 0;
    t->nrec = 0;
    for (i = 0; i < T; i++) {
        uint32_t kc = NONE, e = 3, k, c, j, o[3];
        uint32_t ki = orig ? kinv[i] : 0;
        int prev_path = path;
        pm_pick pick;
        /* the encoder's lists and their cheapest entry, from the state before the
         * triangle (both the neighbour path's choice and the lists' need them) */
        if (orig && version >= 4) pick_listed(&pick, m, t, orig + 3 * i, ki, prev_path, next_new, i + 1);
        path = 2;
        if (i > 0) {
            uint32_t s[3], avail = 0, match = NONE;
            for (j = 0; j < 3; j++) {
                s[j] = find_slot(t, pc[(j + 1) % 3], pc[j]);
                if (s[j] != NONE && !t->used[t->skc[s[j]] / 3]) {
                    avail++;
                    if (orig && t->skc[s[j]] / 3 == ki) match = j;
                } else {
                    s[j] = NONE;
                }
            }
            if (orig && match != NONE && version >= 4) {
                /* the encoder's choice (informative): the neighbour path unless a
                 * list codes the triangle in fewer bits */
                if (pick.bits < HUGE_VAL &&
                    pick.bits + ml_bio_bit_cost(m->adj[pe].p, 0) < neighbour_cost(m, t, orig + 3 * i, pe, s, match))
                    match = NONE;
            }
            if (avail && ml_bio_abit(io, &m->adj[pe], match != NONE)) {
                e = code_edge(io, m, pe, match);
                if (io->bad || s[e] == NONE) return ML_ERR_CORRUPT;
                /* corners (y, x, z) from the slot; which comes first in the original */
                kc = code_rotation(io, &m->r0[e], &m->r2[e], t, t->skc[s[e]], orig ? orig + 3 * i : NULL);
                if (kc == NONE) return ML_ERR_UNSUPPORTED;
                path = 0;
            }
        }
        if (kc == NONE && version >= 4) {
            kc = code_cached(io, m, t, orig ? orig + 3 * i : NULL, ki, &pick, prev_path, next_new, i + 1, &path);
            if (io->bad) return orig ? ML_ERR_UNSUPPORTED : ML_ERR_CORRUPT;
        }
        if (kc == NONE) {
            uint32_t a = orig ? orig[3 * i] : 0;
            int nn = 0;
            e = 3;
            if (next_new < V && version < 4) nn = ml_bio_abit(io, &m->next_new, a == next_new);
            if (nn) {
                a = next_new;
            } else {
                int64_t d = code_signed(io, &m->tz, &m->ts, m->tm, (int64_t)a - prev_a, -(int64_t)prev_a,
                                        (int64_t)V - 1 - prev_a);
                a = (uint32_t)((int64_t)prev_a + d);
            }
            if (io->bad) return ML_ERR_CORRUPT;
            kc = code_slot(io, m->ci, t, a, ki, orig != NULL);
            if (kc == NONE) return orig ? ML_ERR_UNSUPPORTED : ML_ERR_CORRUPT;
        }
        k = kc / 3;
        c = kc % 3;
        for (j = 0; j < 3; j++) o[j] = t->E[3 * k + (c + j) % 3];
        if (orig && (k != ki || o[0] != orig[3 * i] || o[1] != orig[3 * i + 1] || o[2] != orig[3 * i + 2]))
            return ML_ERR_UNSUPPORTED;
        t->used[k] = 1;
        for (j = 0; j < 3; j++) {
            if (big_vertex(t, t->E[3 * k + j])) fen_clear(&t->G, t->slot_of[3 * k + j]);
            t->left[o[j]]--;
            out[3 * i + j] = o[j];
            if (!t->seen[o[j]]) { t->seen[o[j]] = 1; next_new = o[j] + 1; }
            pc[j] = o[j];
        }
        if (version >= 4) {
            cache_update(t, o);
            memmove(t->rec + 3, t->rec, (3 * PM_REC - 3) * sizeof(uint32_t));
            for (j = 0; j < 3; j++) t->rec[j] = o[j];
            if (t->nrec < 3 * PM_REC) t->nrec += 3;
        }
        pe = e;
        prev_a = o[0];
    }
    return ML_OK;
}

/* ------------------------------------------------------------------ entry points */

static ml_status perm_encode(ml_range_encoder *e, uint32_t V, uint32_t T, const uint32_t *dtri,
                             const uint32_t *perm, const uint32_t *tri, const uint32_t *tri_he, int broken,
                             uint32_t version, int vertex_model, int triangles, const ml_allocator *a)
{
    pm_vert v;
    pm_tri t;
    pm_model m;
    ml_bitio io;
    uint32_t *P = NULL, *Q = NULL, *kinv = NULL, *out = NULL, k;
    ml_status st;
    int model, best = 0;
    size_t best_size = 0;
    memset(&t, 0, sizeof(t));
    if ((st = vert_init(&v, V, T, dtri, version, a)) != ML_OK) goto done;
    P = (uint32_t *)ml_alloc_array(a, V, sizeof(uint32_t));
    Q = (uint32_t *)ml_alloc_array(a, V, sizeof(uint32_t));
    kinv = (uint32_t *)ml_alloc_array(a, T, sizeof(uint32_t));
    out = (uint32_t *)ml_alloc_array(a, 3 * (size_t)T, sizeof(uint32_t));
    if (!P || !Q || !kinv || !out) { st = ML_ERR_OUT_OF_MEMORY; goto done; }
    /* the vertex model that codes smaller (unless the caller chose one) */
    for (model = 0; model < 2 && vertex_model < 0; model++) {
        ml_buffer scratch;
        ml_range_encoder se;
        ml_buffer_init(&scratch, a);
        ml_renc_init(&se, &scratch);
        memset(&io, 0, sizeof(io));
        io.enc = &se;
        pm_init(&m);
        vert_reset(&v);
        memcpy(P, perm, (size_t)V * sizeof(uint32_t));
        st = code_vertices(&io, &m, &v, model, P, Q, 1);
        ml_renc_flush(&se);
        if (st == ML_OK && scratch.failed) st = ML_ERR_OUT_OF_MEMORY;
        if (st == ML_OK && (model == 0 || scratch.size < best_size)) { best = model; best_size = scratch.size; }
        ml_buffer_free(&scratch);
        if (st != ML_OK) goto done;
    }
    if (vertex_model >= 0) best = vertex_model;
    memset(&io, 0, sizeof(io));
    io.enc = e;
    pm_init(&m);
    vert_reset(&v);
    memcpy(P, perm, (size_t)V * sizeof(uint32_t));
    if (broken == ML_PERM_BREAK_WALK || broken == ML_PERM_BREAK_RANKS) {
        v.broken = broken;
        code_vertices(&io, &m, &v, best, P, Q, 1);
        st = v.broken == -1 ? ML_OK : ML_ERR_UNSUPPORTED;
        goto done;
    }
    if ((st = code_vertices(&io, &m, &v, best, P, Q, 1)) != ML_OK || !triangles) goto done;
    for (k = 0; k < T; k++) kinv[tri_he[k] / 3] = k;
    if ((st = tri_init(&t, V, T, dtri, perm, 1, a)) != ML_OK) goto done;
    t.broken = broken;
    st = code_triangles(&io, &m, &t, tri, kinv, out, version);
    if (broken) st = t.broken == -1 ? ML_OK : ML_ERR_UNSUPPORTED;
done:
    vert_free(&v, a);
    tri_free(&t, a);
    ml_free(a, P); ml_free(a, Q); ml_free(a, kinv); ml_free(a, out);
    return st;
}

ml_status ml_perm_encode(ml_range_encoder *e, uint32_t V, uint32_t T, const uint32_t *dtri,
                         const uint32_t *perm, const uint32_t *tri, const uint32_t *tri_he,
                         uint32_t version, int vertex_model, int triangles, const ml_allocator *a)
{
    return perm_encode(e, V, T, dtri, perm, tri, tri_he, 0, version, vertex_model, triangles, a);
}

ml_status ml_perm_encode_broken(ml_range_encoder *e, uint32_t V, uint32_t T, const uint32_t *dtri,
                                const uint32_t *perm, const uint32_t *tri, const uint32_t *tri_he, int what,
                                const ml_allocator *a)
{
    return perm_encode(e, V, T, dtri, perm, tri, tri_he, what, ML_FORMAT_VERSION,
                       what == ML_PERM_BREAK_WALK ? 0 : what == ML_PERM_BREAK_RANKS ? 1 : -1, 1, a);
}

ml_status ml_perm_decode(ml_range_decoder *d, uint32_t V, uint32_t T, const uint32_t *dtri,
                         uint32_t *perm, uint32_t *tri, uint32_t version, int triangles, ml_adjacency *earlier,
                         int *have_earlier, const ml_allocator *a)
{
    pm_vert v;
    pm_tri t;
    pm_model m;
    ml_bitio io;
    uint32_t *Q = NULL;
    ml_status st;
    memset(&t, 0, sizeof(t));
    memset(&io, 0, sizeof(io));
    io.dec = d;
    pm_init(&m);
    if ((st = vert_init(&v, V, T, dtri, version, a)) != ML_OK) goto done;
    Q = (uint32_t *)ml_alloc_array(a, V, sizeof(uint32_t));
    if (!Q) { st = ML_ERR_OUT_OF_MEMORY; goto done; }
    if ((st = code_vertices(&io, &m, &v, 0, perm, Q, 0)) != ML_OK) goto done;
    /* the vertex part's structures are not needed by the triangles: freed first (a
     * sixth of the stream setup's peak memory); the earlier neighbours go to the
     * caller */
    if (v.have_earlier && earlier) {
        *earlier = v.earlier;
        *have_earlier = 1;
        v.have_earlier = 0;
    }
    vert_free(&v, a);
    memset(&v, 0, sizeof(v));
    ml_free(a, Q);
    Q = NULL;
    if (!triangles) {
        /* (HEAD flag bit 1) the coded triangles in output numbering, as they are */
        uint32_t i;
        for (i = 0; i < 3 * T; i++) tri[i] = perm[dtri[i]];
        goto done;
    }
    if ((st = tri_init(&t, V, T, dtri, perm, 0, a)) != ML_OK) goto done;
    st = code_triangles(&io, &m, &t, NULL, NULL, tri, version);
done:
    vert_free(&v, a);
    tri_free(&t, a);
    ml_free(a, Q);
    return st;
}
