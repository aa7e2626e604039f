/* Fixed-point arithmetic: division, sine/cosine, angle wrap, encoder scaling.
 * Formats and contracts are in armfw/fixed.h; comments here say why. */
#include "armfw/fixed.h"

#include "armfw/status.h"

q16_t q16_div(q16_t a, q16_t b)
{
    if (b == 0) {
        return a > 0 ? Q16_MAX : a < 0 ? Q16_MIN : 0;
    }
    /* |a| * 2^16 < 2^47, so adding half the divisor cannot overflow int64. */
    int64_t num = (int64_t)a * 65536;
    const int64_t den = b;
    const int64_t half = (den > 0 ? den : -den) / 2;
    /* |num/den| grows by exactly 1/2 whatever the signs; the truncating
     * division then rounds to nearest with ties away from zero. */
    num += num >= 0 ? half : -half;
    return q16_sat(num / den);
}

/* sin(i * pi/512) in Q2.30 for i = 0..256 (a quarter wave in 256 segments),
 * plus one guard point i = 257 so that the mirrored lookup at exactly pi/2
 * (index 256, fraction 0) may read i + 1.  Generated with
 * round(sin(i*pi/512) * 2^30).  Linear interpolation between points of a
 * 1024-segment full wave has a worst-case error of h^2/8 = 4.71e-6 with
 * h = 2 pi/1024; the chord lies inside the curve, so the error is one-sided
 * (towards zero) and sin(0) = 0, sin(pi/2) = 1 stay exact. */
static const q30_t k_quarter_sine[258] = {
    0, 6588356, 13176464, 19764076, 26350943, 32936819,
    39521455, 46104602, 52686014, 59265442, 65842639, 72417357,
    78989349, 85558366, 92124163, 98686491, 105245103, 111799753,
    118350194, 124896179, 131437462, 137973796, 144504935, 151030634,
    157550647, 164064728, 170572633, 177074115, 183568930, 190056834,
    196537583, 203010932, 209476638, 215934457, 222384147, 228825464,
    235258165, 241682010, 248096755, 254502159, 260897982, 267283981,
    273659918, 280025552, 286380643, 292724951, 299058239, 305380268,
    311690799, 317989595, 324276419, 330551034, 336813204, 343062693,
    349299266, 355522689, 361732726, 367929144, 374111709, 380280190,
    386434353, 392573967, 398698801, 404808624, 410903207, 416982319,
    423045732, 429093217, 435124548, 441139496, 447137835, 453119340,
    459083786, 465030947, 470960600, 476872522, 482766489, 488642281,
    494499676, 500338453, 506158392, 511959275, 517740883, 523502998,
    529245404, 534967884, 540670223, 546352205, 552013618, 557654248,
    563273883, 568872310, 574449320, 580004702, 585538248, 591049748,
    596538995, 602005783, 607449906, 612871159, 618269338, 623644239,
    628995660, 634323400, 639627258, 644907034, 650162530, 655393548,
    660599890, 665781362, 670937767, 676068911, 681174602, 686254647,
    691308855, 696337036, 701339000, 706314559, 711263525, 716185713,
    721080937, 725949013, 730789757, 735602987, 740388522, 745146182,
    749875788, 754577161, 759250125, 763894504, 768510122, 773096806,
    777654384, 782182683, 786681534, 791150767, 795590213, 799999706,
    804379079, 808728167, 813046808, 817334838, 821592095, 825818421,
    830013654, 834177638, 838310216, 842411232, 846480531, 850517961,
    854523370, 858496606, 862437520, 866345964, 870221790, 874064853,
    877875009, 881652112, 885396022, 889106597, 892783698, 896427186,
    900036924, 903612776, 907154608, 910662286, 914135678, 917574653,
    920979082, 924348837, 927683790, 930983817, 934248793, 937478595,
    940673101, 943832191, 946955747, 950043650, 953095785, 956112036,
    959092290, 962036435, 964944360, 967815955, 970651112, 973449725,
    976211688, 978936898, 981625251, 984276646, 986890984, 989468165,
    992008094, 994510675, 996975812, 999403415, 1001793390, 1004145648,
    1006460100, 1008736660, 1010975242, 1013175761, 1015338134, 1017462281,
    1019548121, 1021595575, 1023604567, 1025575020, 1027506862, 1029400018,
    1031254418, 1033069992, 1034846671, 1036584389, 1038283080, 1039942680,
    1041563127, 1043144360, 1044686319, 1046188946, 1047652185, 1049075980,
    1050460278, 1051805027, 1053110176, 1054375676, 1055601479, 1056787540,
    1057933813, 1059040255, 1060106826, 1061133483, 1062120190, 1063066909,
    1063973603, 1064840240, 1065666786, 1066453210, 1067199483, 1067905576,
    1068571464, 1069197120, 1069782521, 1070327646, 1070832474, 1071296985,
    1071721163, 1072104991, 1072448455, 1072751542, 1073014240, 1073236540,
    1073418433, 1073559913, 1073660973, 1073721611, 1073741824, 1073721611,
};

/* 2^48 / (2 pi): Q16.16 rad -> binary angle with 32 extra fraction bits. */
#define BAM_PER_Q16_Q32 UINT64_C(44798133900177)

/* angle (Q16.16 rad) -> binary angle = angle / (2 pi) * 2^32, modulo 2^32.
 * A one-multiply version (a 32-bit reciprocal) would be off by up to 2e-5
 * rad at the ends of the Q16.16 range; instead the reciprocal keeps 45
 * significant bits and the angle is split at bit 16 so both partial products
 * fit in 64 bits.  Only the product modulo 2^64 is needed (the result is
 * taken modulo one turn), so unsigned wrap-around arithmetic is exact.
 * |error| < 0.3 binary-angle lsb (4e-10 rad) for every input; the period
 * is the true 2 pi, not the rounded FX_TWO_PI_Q16. */
static bam32_t rad_to_bam(q16_t angle)
{
    const int64_t hi = (int64_t)angle >> 16;    /* floor(angle / 2^16), in [-2^15, 2^15) */
    const uint64_t lo = (uint64_t)angle & 0xFFFFu;
    const uint64_t prod = ((uint64_t)hi * BAM_PER_Q16_Q32 << 16) + lo * BAM_PER_Q16_Q32;
    return (bam32_t)((prod + (UINT64_C(1) << 31)) >> 32);
}

static q30_t sine_of_bam(bam32_t b)
{
    const uint32_t quadrant = b >> 30;
    uint32_t pos = b & 0x3FFFFFFFu; /* position inside the quadrant, 2^30 = pi/2 */
    if (quadrant & 1u) {
        pos = 0x40000000u - pos; /* sin(pi/2 + x) = sin(pi/2 - x); pos in [1, 2^30] */
    }
    const uint32_t i = pos >> 22;               /* segment 0..256 */
    const uint32_t frac = (pos >> 6) & 0xFFFFu; /* Q0.16 inside the segment */
    const int32_t y0 = k_quarter_sine[i];
    const int32_t dy = k_quarter_sine[i + 1] - y0;
    const q30_t y = y0 + (q30_t)(((int64_t)dy * frac + (1 << 15)) >> 16);
    return (quadrant & 2u) ? -y : y;
}

q30_t fx_sin(q16_t angle) { return sine_of_bam(rad_to_bam(angle)); }

q30_t fx_cos(q16_t angle) { return sine_of_bam(rad_to_bam(angle) + 0x40000000u); }

void fx_sincos(q16_t angle, q30_t *sin_out, q30_t *cos_out)
{
    const bam32_t b = rad_to_bam(angle);
    *sin_out = sine_of_bam(b);
    *cos_out = sine_of_bam(b + 0x40000000u);
}

q16_t fx_wrap_pi(q16_t angle)
{
    const q16_t hi = FX_TWO_PI_Q16 - FX_PI_Q16; /* exclusive upper end */
    if (angle >= -FX_PI_Q16 && angle < hi) {
        return angle;
    }
    /* 32-bit remainder (a hardware divide on Cortex-M) lands in (-2 pi, 2 pi)
     * with the sign of the input; one correction brings it into range. */
    q16_t r = angle % FX_TWO_PI_Q16;
    if (r < -FX_PI_Q16) {
        r += FX_TWO_PI_Q16;
    } else if (r >= hi) {
        r -= FX_TWO_PI_Q16;
    }
    return r;
}

uint32_t fx_isqrt64(uint64_t x)
{
    uint64_t rem = x;
    uint64_t root = 0;
    uint64_t bit = UINT64_C(1) << 62;
    while (bit > rem) {
        bit >>= 2;
    }
    while (bit != 0) {
        if (rem >= root + bit) {
            rem -= root + bit;
            root = (root >> 1) + bit;
        } else {
            root >>= 1;
        }
        bit >>= 2;
    }
    return (uint32_t)root;
}

uq32_t fx_tick_uq32(uint32_t tick_us)
{
    /* tick_us < 10^6 keeps the result below 2^32 (tick < 1 s). */
    return (uq32_t)((((uint64_t)tick_us << 32) + 500000u) / 1000000u);
}

q16_t fx_tick_rate_q16(uint32_t tick_us)
{
    return (q16_t)(((UINT64_C(1000000) << 16) + tick_us / 2) / tick_us);
}

int fx_encoder_init(fx_encoder_t *enc, int32_t counts_per_rev)
{
    if (enc == 0) {
        return ARMFW_E_NULL;
    }
    if (counts_per_rev < FX_ENCODER_CPR_MIN || counts_per_rev > FX_ENCODER_CPR_MAX) {
        return ARMFW_E_CONFIG;
    }
    enc->counts_per_rev = counts_per_rev;
    /* 2 pi / N with 47 fraction bits: >= 26 significant bits even at
     * N = 2^24 (a Q32.32 factor would keep only 11 there). */
    const int64_t two_pi_q47 = FX_TWO_PI_Q32 * 32768;
    enc->rad_per_count = (two_pi_q47 + counts_per_rev / 2) / counts_per_rev;
    return ARMFW_OK;
}

/* More than this many turns saturates Q16.16 anyway (32768 rad = 5215.2
 * turns); clamping first keeps counts * rad_per_count < 5216 * 2 pi * 2^47
 * < 2^62. */
#define ENCODER_MAX_TURNS 5216

q16_t fx_counts_to_rad(const fx_encoder_t *enc, int32_t counts)
{
    const int64_t lim = (int64_t)enc->counts_per_rev * ENCODER_MAX_TURNS;
    int64_t c = counts;
    c = c > lim ? lim : c < -lim ? -lim : c;
    return q16_sat((c * enc->rad_per_count + (INT64_C(1) << 30)) >> 31);
}

int32_t fx_rad_to_counts(const fx_encoder_t *enc, q16_t rad)
{
    /* turns = rad / (2 pi) in Q32.32 (|turns| < 5216 < 2^13): the same
     * 45-bit reciprocal and split as rad_to_bam(), without the modulo; each
     * shift drops < 1 lsb (2^-32 turn).  Then counts = turns * N, split into
     * whole turns (exact) and the fraction of a turn (a 32 x 25-bit product). */
    const int64_t hi = (int64_t)rad >> 16;
    const uint64_t lo = (uint64_t)rad & 0xFFFFu;
    const int64_t turns_q32 = ((hi * (int64_t)BAM_PER_Q16_Q32) >> 16) +
                              (int64_t)((lo * BAM_PER_Q16_Q32) >> 32);
    const int64_t whole = turns_q32 >> 32; /* floor */
    const uint64_t frac = (uint64_t)turns_q32 & 0xFFFFFFFFu;
    const int64_t n = enc->counts_per_rev;
    const int64_t counts = whole * n + (int64_t)((frac * (uint64_t)n + (UINT64_C(1) << 31)) >> 32);
    return counts > INT32_MAX ? INT32_MAX : counts < INT32_MIN ? INT32_MIN : (int32_t)counts;
}
