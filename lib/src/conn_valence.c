#include "conn_valence.h"

#include <string.h>
#include "conn_alist.h"
#include "conn_bitio.h"
#include "memory.h"

/* Vertex ids of the process: real vertices 0, 1, ... in traversal order; dummy
 * vertices DUMMY_BIT | k. */
#define DUMMY_BIT 0x80000000u
#define CUR_LIST ML_NONE  /* encoder: lid of the current list's root */

enum { OP_ADD = 0, OP_SPLIT = 1, OP_MERGE = 2 };

/* Adaptive models (spec/format.md 4.3 names them). */
#define VAL_CTX 10       /* see val_ctx() */
#define VAL_UNARY 12     /* valence - 3 in unary up to 12, then an escape */
#define EGP 24           /* Exp-Golomb prefix states */

typedef struct vc_model {
    ml_abit more;                      /* another component follows */
    ml_abit op;                        /* the gate's third vertex is not new */
    ml_abit merge;                     /* ... and lies on a list of the stack */
    ml_abit dummy;                     /* a new vertex is a dummy */
    ml_abit val[VAL_CTX][VAL_UNARY];   /* valence - 3 > k */
    ml_abit val_esc[EGP];
    ml_abit dval[EGP];                 /* dummy valence - 3 */
    ml_abit off[EGP];                  /* split offset, from the nearer end */
    ml_abit side;
    ml_abit fa[EGP];                   /* free edges going with the focus's list */
    ml_abit stack[EGP];                /* merge: list on the stack, from the top */
    ml_abit pos[EGP];                  /* merge: position in that list */
} vc_model;

typedef struct vc_list { uint32_t root, focus; } vc_list;

typedef struct vc {
    ml_alist al;
    vc_list cur;                 /* cur.root == 0: no current list */
    vc_list *stack;
    uint32_t depth, stack_cap;
    uint32_t *work;              /* occurrences to examine for fullness */
    uint32_t work_n, work_cap;
    uint32_t V, T;
    uint32_t real, dummies;      /* vertices created */
    uint32_t tris, dummy_tris;   /* triangles conquered */
    uint32_t *val_real;          /* V: valence of each real vertex */
    uint32_t *val_dummy;
    uint32_t dummy_cap;
    uint32_t *tri_out;           /* decoder: 3T */
    ml_bitio io;
    vc_model mod;
    const ml_allocator *a;
    /* encoder */
    const ml_hmesh *m;
    uint32_t *eid;               /* Vc: process id of each mesh vertex, or ML_NONE */
    uint32_t *deg;               /* Vc: valence in the closed mesh */
    uint32_t *out_occ;           /* 3 Tc: the occurrence whose out-gate a half-edge is */
    uint8_t *conq;               /* Tc: conquered */
    uint32_t *tri_he;
    int broken;                  /* encoder: the process disagrees with the mesh (a bug) */
    ml_valence_stats stats;
} vc;

static void model_init(vc_model *m)
{
    ml_abit_init((ml_abit *)(void *)m, sizeof(*m) / sizeof(ml_abit));
}

/* ------------------------------------------------------------------ state */

static ml_status vc_init(vc *s, uint32_t V, uint32_t T, const ml_hmesh *m, const ml_allocator *a)
{
    memset(s, 0, sizeof(*s));
    s->V = V;
    s->T = T;
    s->m = m;
    s->a = a;
    model_init(&s->mod);
    if (!ml_alist_init(&s->al, a, 64 + (V < 0x10000000u ? V : 0x10000000u) / 2, m != NULL)) return ML_ERR_OUT_OF_MEMORY;
    s->stack_cap = 16;
    s->work_cap = 64;
    s->dummy_cap = 16;
    s->stack = (vc_list *)ml_alloc_array(a, s->stack_cap, sizeof(vc_list));
    s->work = (uint32_t *)ml_alloc_array(a, s->work_cap, sizeof(uint32_t));
    s->val_dummy = (uint32_t *)ml_alloc_array(a, s->dummy_cap, sizeof(uint32_t));
    s->val_real = (uint32_t *)ml_alloc_array(a, V, sizeof(uint32_t));
    if (!s->stack || !s->work || !s->val_dummy || !s->val_real) return ML_ERR_OUT_OF_MEMORY;
    return ML_OK;
}

static void vc_free(vc *s)
{
    ml_alist_free(&s->al);
    ml_free(s->a, s->stack);
    ml_free(s->a, s->work);
    ml_free(s->a, s->val_dummy);
    ml_free(s->a, s->val_real);
    ml_free(s->a, s->eid);
    ml_free(s->a, s->deg);
    ml_free(s->a, s->out_occ);
    ml_free(s->a, s->conq);
}

static int grow_u32(const ml_allocator *a, uint32_t **arr, uint32_t *cap, size_t elem)
{
    uint32_t nc = *cap * 2;
    void *p;
    if (*cap > 0x3FFFFFFFu) return 0;
    p = ml_alloc_array(a, nc, elem);
    if (!p) return 0;
    memcpy(p, *arr, (size_t)*cap * elem);
    ml_free(a, *arr);
    *arr = (uint32_t *)p;
    *cap = nc;
    return 1;
}

/* A new vertex of the process; ML_NONE when the stream has more than the header
 * allows (real) or than any valid stream can have (dummies: one per boundary loop,
 * each of at least three real vertices). */
static uint32_t new_vertex(vc *s, int dummy, uint32_t valence)
{
    if (!dummy) {
        if (s->real >= s->V) return ML_NONE;
        s->val_real[s->real] = valence;
        return s->real++;
    }
    if (s->dummies >= s->V / 3) return ML_NONE;
    if (s->dummies == s->dummy_cap && !grow_u32(s->a, &s->val_dummy, &s->dummy_cap, sizeof(uint32_t)))
        return ML_NONE - 1;
    s->val_dummy[s->dummies] = valence;
    return DUMMY_BIT | s->dummies++;
}

/* Conquers triangle (a, b, c) (process ids, counter-clockwise); he is the encoder's
 * half-edge of the triangle leaving a. Returns 0 if the stream is invalid. */
static int emit(vc *s, uint32_t a, uint32_t b, uint32_t c, uint32_t he)
{
    if (a == b || b == c || c == a) return 0;
    if (s->m) {
        const uint32_t *vx = s->m->vertex;
        if (s->eid[vx[he]] != a || s->eid[vx[ml_he_next(he)]] != b || s->eid[vx[ml_he_prev(he)]] != c ||
            s->conq[he / 3])
            s->broken = 1;
        s->conq[he / 3] = 1;
    }
    if ((a | b | c) & DUMMY_BIT) {
        /* at most one dummy triangle per boundary edge, one boundary edge per vertex */
        if (++s->dummy_tris > s->V) return 0;
        return 1;
    }
    if (s->tris >= s->T) return 0;
    if (s->tri_out) {
        s->tri_out[3 * s->tris] = a;
        s->tri_out[3 * s->tris + 1] = b;
        s->tri_out[3 * s->tris + 2] = c;
    }
    if (s->m) s->tri_he[s->tris] = he;
    s->tris++;
    return 1;
}

static void set_out(vc *s, uint32_t node, uint32_t he)
{
    if (!s->m) return;
    s->al.aux[node] = he;
    s->out_occ[he] = node;
}

static uint32_t out_of(const vc *s, uint32_t node) { return s->m ? s->al.aux[node] : 0; }

static int push_work(vc *s, uint32_t x)
{
    if (s->work_n == s->work_cap && !grow_u32(s->a, &s->work, &s->work_cap, sizeof(uint32_t))) return 0;
    s->work[s->work_n++] = x;
    return 1;
}

/* Removes the full occurrences of list L, starting from the candidates (examined
 * first to last; later ones are those that a removal touched, latest first). A
 * full occurrence o closes triangle (o, next, prev) and leaves; a list of three
 * full occurrences closes its last triangle and ends (L->root becomes 0). */
static ml_status resolve(vc *s, vc_list *L, const uint32_t *cand, int ncand)
{
    ml_alist *al = &s->al;
    int i;
    s->work_n = 0;
    for (i = ncand - 1; i >= 0; i--)
        if (!push_work(s, cand[i])) return ML_ERR_OUT_OF_MEMORY;
    while (s->work_n > 0) {
        uint32_t o = s->work[--s->work_n], p, n;
        if (al->fr[o] != 0) continue;  /* not full, or already gone (ML_NONE) */
        p = al->pv[o];
        n = al->nx[o];
        if (ml_alist_size(al, L->root) == 3) {
            if (al->fr[p] != 0 || al->fr[n] != 0) return ML_ERR_CORRUPT;
            if (!emit(s, al->vtx[o], al->vtx[n], al->vtx[p], out_of(s, o))) return ML_ERR_CORRUPT;
            al->fr[o] = al->fr[n] = al->fr[p] = ML_NONE;
            L->root = 0;
            s->work_n = 0;
            return ML_OK;
        }
        if (al->fr[p] == 0 || al->fr[n] == 0) return ML_ERR_CORRUPT;
        if (!emit(s, al->vtx[o], al->vtx[n], al->vtx[p], out_of(s, o))) return ML_ERR_CORRUPT;
        if (s->m) set_out(s, p, s->m->opp[ml_he_next(out_of(s, o))]);
        L->root = ml_alist_remove(al, o);
        al->fr[o] = ML_NONE;
        al->fr[p]--;
        al->fr[n]--;
        if (L->focus == o) {
            /* the focus moves to the neighbour with fewer free edges (the previous
             * one on a tie) */
            L->focus = al->fr[n] < al->fr[p] ? n : p;
        }
        if (!push_work(s, n) || !push_work(s, p)) return ML_ERR_OUT_OF_MEMORY;
    }
    return ML_OK;
}

static void mark_current(vc *s)
{
    if (s->m && s->cur.root) s->al.lid[s->cur.root] = CUR_LIST;
}

static ml_status push_list(vc *s, vc_list L)
{
    if (s->depth == s->stack_cap) {
        vc_list *p;
        if (s->stack_cap > 0x3FFFFFFu) return ML_ERR_OUT_OF_MEMORY;
        p = (vc_list *)ml_alloc_array(s->a, 2 * (size_t)s->stack_cap, sizeof(vc_list));
        if (!p) return ML_ERR_OUT_OF_MEMORY;
        memcpy(p, s->stack, s->depth * sizeof(vc_list));
        ml_free(s->a, s->stack);
        s->stack = p;
        s->stack_cap *= 2;
    }
    if (s->m) s->al.lid[L.root] = s->depth;
    s->stack[s->depth++] = L;
    return ML_OK;
}

/* The current list ended: the next one comes from the stack (if any). */
static void next_list(vc *s)
{
    if (!s->cur.root && s->depth > 0) s->cur = s->stack[--s->depth];
    mark_current(s);
}

/* ------------------------------------------------------------------ operations */

static ml_status op_add(vc *s, uint32_t wid, uint32_t valence)
{
    ml_alist *al = &s->al;
    uint32_t f = s->cur.focus, n = al->nx[f], he = out_of(s, f), o, cand[2];
    ml_status st;
    if (!(o = ml_alist_new(al, wid, valence - 2))) return ML_ERR_OUT_OF_MEMORY;
    if (!emit(s, al->vtx[f], al->vtx[n], wid, he)) return ML_ERR_CORRUPT;
    s->cur.root = ml_alist_insert_after(al, f, o);
    if (s->m) {
        set_out(s, f, s->m->opp[ml_he_prev(he)]);
        set_out(s, o, s->m->opp[ml_he_next(he)]);
    }
    al->fr[f]--;
    al->fr[n]--;
    cand[0] = f; cand[1] = n;
    if ((st = resolve(s, &s->cur, cand, 2)) != ML_OK) return st;
    next_list(s);
    return ML_OK;
}

/* Common part of split and merge: triangle (f, n, w) joins f to occurrence w (of
 * which a copy wb goes before n); free_a of w's free edges stay with w (after f),
 * the rest but the two new edges go with wb. */
static ml_status link_w(vc *s, uint32_t w, uint32_t free_a, uint32_t *wb_out)
{
    ml_alist *al = &s->al;
    uint32_t f = s->cur.focus, n = al->nx[f], x = al->pv[w], m = al->fr[w], he = out_of(s, f), wb;
    if (m < 2 || free_a > m - 2) return ML_ERR_CORRUPT;
    if (!emit(s, al->vtx[f], al->vtx[n], al->vtx[w], he)) return ML_ERR_CORRUPT;
    if (!(wb = ml_alist_new(al, al->vtx[w], m - 2 - free_a))) return ML_ERR_OUT_OF_MEMORY;
    al->fr[w] = free_a;
    al->nx[f] = w; al->pv[w] = f;
    al->nx[x] = wb; al->pv[wb] = x;
    al->nx[wb] = n; al->pv[n] = wb;
    if (s->m) {
        set_out(s, f, s->m->opp[ml_he_prev(he)]);
        set_out(s, wb, s->m->opp[ml_he_next(he)]);
    }
    al->fr[f]--;
    al->fr[n]--;
    *wb_out = wb;
    return ML_OK;
}

static ml_status op_split(vc *s, uint32_t w, uint32_t free_a)
{
    ml_alist *al = &s->al;
    uint32_t f = s->cur.focus, n = al->nx[f], wb, left, cand[2];
    vc_list A, B;
    ml_status st;
    if ((st = link_w(s, w, free_a, &wb)) != ML_OK) return st;
    /* the sequence n .. x w .. f becomes B = n .. x wb and A = w .. f */
    ml_alist_to_front(al, n);
    A.root = ml_alist_cut_before(al, w, &left);
    A.focus = f;
    B.root = ml_alist_join(al, left, wb);
    B.focus = n;
    cand[0] = f; cand[1] = w;
    if ((st = resolve(s, &A, cand, 2)) != ML_OK) return st;
    cand[0] = n; cand[1] = wb;
    if ((st = resolve(s, &B, cand, 2)) != ML_OK) return st;
    /* the shorter list goes on; the other waits */
    if (A.root && B.root) {
        if (ml_alist_size(al, B.root) < ml_alist_size(al, A.root)) { vc_list t = A; A = B; B = t; }
        if ((st = push_list(s, B)) != ML_OK) return st;
        s->cur = A;
    } else {
        s->cur = A.root ? A : B;
    }
    mark_current(s);
    next_list(s);
    return ML_OK;
}

static ml_status op_merge(vc *s, uint32_t k, uint32_t w, uint32_t free_a)
{
    ml_alist *al = &s->al;
    uint32_t f = s->cur.focus, n = al->nx[f], wb, c, lr, cand[4], i;
    ml_status st;
    if ((st = link_w(s, w, free_a, &wb)) != ML_OK) return st;
    /* n .. p f + w y .. x + wb */
    c = ml_alist_to_front(al, n);
    lr = ml_alist_to_front(al, w);
    s->cur.root = ml_alist_join(al, ml_alist_join(al, c, lr), wb);
    for (i = k; i + 1 < s->depth; i++) {
        s->stack[i] = s->stack[i + 1];
        if (s->m) s->al.lid[s->stack[i].root] = i;
    }
    s->depth--;
    cand[0] = f; cand[1] = w; cand[2] = wb; cand[3] = n;
    if ((st = resolve(s, &s->cur, cand, 4)) != ML_OK) return st;
    mark_current(s);
    next_list(s);
    return ML_OK;
}

/* ------------------------------------------------------------------ symbols */

/* Valence context: the sum of the valences of the gate's two vertices, 8..16
 * (clamped) -> 0..8; 9 when one is a dummy. */
static uint32_t sum_ctx(uint32_t a, uint32_t b)
{
    uint32_t sum = a > 16 || b > 16 ? 16 : a + b;
    return (sum < 8 ? 8 : sum > 16 ? 16 : sum) - 8;
}

static uint32_t val_ctx(const vc *s, uint32_t f, uint32_t n)
{
    if ((f | n) & DUMMY_BIT) return VAL_CTX - 1;
    return sum_ctx(s->val_real[f], s->val_real[n]);
}

/* A real vertex's valence (>= 3) in context ctx; returns 0 on a bad stream. */
static uint32_t code_valence(vc *s, uint32_t ctx, uint32_t v)
{
    ml_bitio *io = &s->io;
    uint32_t sym = v - 3, k, max = s->T - 1;  /* a valence is at most T + 2 */
    for (k = 0; k < VAL_UNARY; k++)
        if (!ml_bio_abit(io, &s->mod.val[ctx][k], sym > k)) break;
    if (k == VAL_UNARY)
        k = VAL_UNARY + ml_bio_eg(io, s->mod.val_esc, EGP, sym - VAL_UNARY, max < VAL_UNARY ? 0 : max - VAL_UNARY);
    if (io->bad || s->T == 0 || k > max) { io->bad = 1; return 0; }
    return k + 3;
}

/* The gate step of the current list's focus: find (encoder) or read (decoder) what
 * the triangle on its gate is, then conquer it. */
static ml_status gate(vc *s)
{
    ml_alist *al = &s->al;
    ml_bitio *io = &s->io;
    uint32_t f = s->cur.focus, n = al->nx[f], len = ml_alist_size(al, s->cur.root);
    int can_split = len >= 5, can_merge = s->depth > 0;
    int op = OP_ADD, dummy = 0;
    uint32_t val = 0, d = 0, si = 0, pos = 0, fa = 0, w = 0, wv = 0, k = 0;
    if (s->m) {
        const ml_hmesh *m = s->m;
        uint32_t he = al->aux[f], c, i = 0, root;
        wv = m->vertex[ml_he_prev(he)];
        if (s->eid[wv] == ML_NONE) {
            dummy = wv >= m->V;
            val = s->deg[wv];
        } else {
            /* the occurrence of w whose gap holds the triangle: turn clockwise around
             * w from it to the gap's out-gate, counting the free edges passed */
            c = ml_he_prev(he);
            while (!s->conq[m->opp[c] / 3]) { c = ml_he_next(m->opp[c]); i++; }
            w = s->out_occ[c];
            fa = i - 1;
            root = ml_alist_root(al, w);
            if (al->lid[root] == CUR_LIST) {
                uint32_t rw = ml_alist_rank(al, w), rn = ml_alist_rank(al, n);
                s->cur.root = n;
                op = OP_SPLIT;
                d = (rw + len - rn) % len;
                if (!can_split || d < 2 || d > len - 3) { s->broken = 1; return ML_ERR_UNSUPPORTED; }
            } else {
                vc_list *L;
                uint32_t ll = ml_alist_size(al, root), rw, rf;
                k = al->lid[root];
                L = &s->stack[k];
                rw = ml_alist_rank(al, w);
                rf = ml_alist_rank(al, L->focus);
                L->root = L->focus;
                al->lid[L->root] = k;
                op = OP_MERGE;
                si = s->depth - 1 - k;
                pos = (rw + ll - rf) % ll;
            }
        }
    }
    /* the operation */
    if (can_split || can_merge) {
        if (ml_bio_abit(io, &s->mod.op, op != OP_ADD)) {
            int mg = can_split && can_merge ? ml_bio_abit(io, &s->mod.merge, op == OP_MERGE) : can_merge;
            op = mg ? OP_MERGE : OP_SPLIT;
        } else {
            op = OP_ADD;
        }
    }
    if (op == OP_ADD) {
        uint32_t id;
        dummy = ml_bio_abit(io, &s->mod.dummy, dummy);
        if (dummy) {
            val = ml_bio_eg(io, s->mod.dval, EGP, val - 3, s->V < 3 ? 0 : s->V - 3) + 3;
        } else {
            val = code_valence(s, val_ctx(s, al->vtx[f], al->vtx[n]), val);
        }
        if (io->bad) return ML_ERR_CORRUPT;
        id = new_vertex(s, dummy, val);
        if (id == ML_NONE) return ML_ERR_CORRUPT;
        if (id == ML_NONE - 1) return ML_ERR_OUT_OF_MEMORY;
        if (s->m) s->eid[wv] = id;
        s->stats.adds++;
        s->stats.dummies += dummy;
        return op_add(s, id, val);
    }
    if (op == OP_SPLIT) {
        /* w is at d = 2 .. len-3 counting from n forward: the nearer end's distance,
         * then which end */
        uint32_t M = len - 4, u = d - 2, mag = u < M - 1 - u ? u : M - 1 - u, side = u != mag;
        mag = ml_bio_eg(io, s->mod.off, EGP, mag, (M - 1) / 2);
        if (2 * mag + 1 != M) side = (uint32_t)ml_bio_abit(io, &s->mod.side, (int)side);
        else side = 0;
        if (io->bad) return ML_ERR_CORRUPT;
        u = side ? M - 1 - mag : mag;
        d = u + 2;
        if (!s->m) {
            uint32_t rn = ml_alist_rank(al, n);
            w = ml_alist_select(al, n, (rn + d) % len);
            s->cur.root = w;
        }
    } else {
        uint32_t ll;
        vc_list *L;
        si = s->depth == 1 ? 0 : ml_bio_eg(io, s->mod.stack, EGP, si, s->depth - 1);
        if (io->bad) return ML_ERR_CORRUPT;
        k = s->depth - 1 - si;
        L = &s->stack[k];
        ll = ml_alist_size(al, L->root);
        pos = ml_bio_eg(io, s->mod.pos, EGP, pos, ll - 1);
        if (io->bad) return ML_ERR_CORRUPT;
        if (!s->m) {
            uint32_t rf = ml_alist_rank(al, L->focus);
            w = ml_alist_select(al, L->focus, (rf + pos) % ll);
            L->root = w;
        }
    }
    {
        uint32_t m = al->fr[w];
        if (m < 2) return ML_ERR_CORRUPT;
        fa = m == 2 ? 0 : ml_bio_eg(io, s->mod.fa, EGP, fa, m - 2);
        if (io->bad) return ML_ERR_CORRUPT;
    }
    if (op == OP_SPLIT) { s->stats.splits++; return op_split(s, w, fa); }
    s->stats.merges++;
    return op_merge(s, k, w, fa);
}

/* A connected component from its start triangle (v0, v1, v2) of valences val[]. */
static ml_status component(vc *s, const uint32_t *val, uint32_t t0)
{
    ml_alist *al = &s->al;
    uint32_t id[3], o[3], i;
    ml_status st;
    for (i = 0; i < 3; i++) {
        id[i] = new_vertex(s, 0, val[i]);
        if (id[i] == ML_NONE) return ML_ERR_CORRUPT;
        if (!(o[i] = ml_alist_new(al, id[i], val[i] - 2))) return ML_ERR_OUT_OF_MEMORY;
        if (s->m) s->eid[s->m->vertex[3 * t0 + i]] = id[i];
    }
    if (!emit(s, id[0], id[1], id[2], 3 * t0)) return ML_ERR_CORRUPT;
    /* the list runs against the triangle: v0, v2, v1 */
    al->nx[o[0]] = o[2]; al->nx[o[2]] = o[1]; al->nx[o[1]] = o[0];
    al->pv[o[0]] = o[1]; al->pv[o[1]] = o[2]; al->pv[o[2]] = o[0];
    s->cur.root = ml_alist_join(al, ml_alist_join(al, o[0], o[2]), o[1]);
    s->cur.focus = o[0];
    if (s->m) {
        set_out(s, o[0], s->m->opp[3 * t0 + 2]);
        set_out(s, o[2], s->m->opp[3 * t0 + 1]);
        set_out(s, o[1], s->m->opp[3 * t0]);
    }
    mark_current(s);
    s->stats.components++;
    while (s->cur.root) {
        if ((st = gate(s)) != ML_OK) return st;
        if (s->broken) return ML_ERR_UNSUPPORTED;
    }
    return ML_OK;
}

/* The three valences of a component's start triangle, in the contexts of the sums
 * 6 + 6, v0 + 6 and v0 + v1. */
static ml_status start_valences(vc *s, uint32_t *val)
{
    uint32_t i;
    for (i = 0; i < 3; i++) {
        val[i] = code_valence(s, sum_ctx(i > 0 ? val[0] : 6, i > 1 ? val[1] : 6), val[i]);
        if (s->io.bad) return ML_ERR_CORRUPT;
    }
    return ML_OK;
}

/* ------------------------------------------------------------------ entry points */

ml_status ml_valence_encode(const ml_hmesh *m, ml_range_encoder *e, uint32_t *order, uint32_t *tri_he,
                            ml_valence_stats *stats, const ml_allocator *a)
{
    vc s;
    ml_status st;
    uint32_t t, v, h, next_id;
    if ((st = vc_init(&s, m->V, m->T, m, a)) != ML_OK) { vc_free(&s); return st; }
    s.io.enc = e;
    s.tri_he = tri_he;
    s.eid = (uint32_t *)ml_alloc_array(a, m->Vc, sizeof(uint32_t));
    s.deg = (uint32_t *)ml_alloc_zeroed(a, m->Vc, sizeof(uint32_t));
    s.out_occ = (uint32_t *)ml_alloc_array(a, 3 * (size_t)m->Tc, sizeof(uint32_t));
    s.conq = (uint8_t *)ml_alloc_zeroed(a, m->Tc, 1);
    if (!s.eid || !s.deg || !s.out_occ || !s.conq) { vc_free(&s); return ML_ERR_OUT_OF_MEMORY; }
    for (v = 0; v < m->Vc; v++) s.eid[v] = ML_NONE;
    for (h = 0; h < 3 * m->Tc; h++) s.deg[m->vertex[h]]++;
    for (t = 0; t < m->T; t++) {
        uint32_t val[3];
        if (s.conq[t]) continue;
        ml_bio_abit(&s.io, &s.mod.more, 1);
        for (v = 0; v < 3; v++) val[v] = s.deg[m->vertex[3 * t + v]];
        if ((st = start_valences(&s, val)) != ML_OK || (st = component(&s, val, t)) != ML_OK) break;
    }
    if (st == ML_OK) {
        ml_bio_abit(&s.io, &s.mod.more, 0);
        if (s.tris != m->T || s.broken) st = ML_ERR_UNSUPPORTED;
    }
    if (st == ML_OK) {
        next_id = s.real;
        for (v = 0; v < m->V; v++) order[v] = s.eid[v] != ML_NONE ? s.eid[v] : next_id++;
        if (stats) *stats = s.stats;
    }
    vc_free(&s);
    return st;
}

ml_status ml_valence_decode(ml_range_decoder *d, uint32_t V, uint32_t T, uint32_t *tri, uint32_t *used,
                            const ml_allocator *a)
{
    vc s;
    ml_status st;
    if ((st = vc_init(&s, V, T, NULL, a)) != ML_OK) { vc_free(&s); return st; }
    s.io.dec = d;
    s.tri_out = tri;
    for (;;) {
        uint32_t val[3] = { 0, 0, 0 };
        int more = ml_bio_abit(&s.io, &s.mod.more, 0);
        if (s.io.bad) { st = ML_ERR_CORRUPT; break; }
        if (!more) break;
        if ((st = start_valences(&s, val)) != ML_OK || (st = component(&s, val, 0)) != ML_OK) break;
    }
    if (st == ML_OK && s.tris != T) st = ML_ERR_CORRUPT;
    *used = s.real;
    vc_free(&s);
    return st;
}
