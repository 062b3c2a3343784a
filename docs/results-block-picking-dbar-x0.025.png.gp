# cosil plot: redraw with  gnuplot results-block-picking-dbar-x0.025.png.gp
set terminal pngcairo size 1680,386 font "DejaVu Sans,10" noenhanced
set output "results-block-picking-dbar-x0.025.png"
set grid
set key noenhanced font ",8"
set multiplot layout 1,3 title "Block-Picking at 2.5 % (rho 0.2, B 16): COSIL over D-bar, seeds 100-101"
set title "block-picking"
set xlabel "environment steps"
set ylabel "success rate"
set key below left horizontal maxcols 2
set yrange [-0.02:1.02]
unset logscale y
plot "results-block-picking-dbar-x0.025.png.dat" index 0 using 1:($2-$3):($2+$3) with filledcurves lc rgb "#0072B2" fs transparent solid 0.18 noborder notitle, \
     '' index 0 using 1:2 with lines lw 2 lc rgb "#0072B2" title "cosil target_divergence=0.1 (2 seeds)", \
     "results-block-picking-dbar-x0.025.png.dat" index 1 using 1:($2-$3):($2+$3) with filledcurves lc rgb "#D55E00" fs transparent solid 0.18 noborder notitle, \
     '' index 1 using 1:2 with lines lw 2 lc rgb "#D55E00" title "cosil target_divergence=0.2 (2 seeds)", \
     "results-block-picking-dbar-x0.025.png.dat" index 2 using 1:($2-$3):($2+$3) with filledcurves lc rgb "#009E73" fs transparent solid 0.18 noborder notitle, \
     '' index 2 using 1:2 with lines lw 2 lc rgb "#009E73" title "cosil target_divergence=0.3 (2 seeds)", \
     "results-block-picking-dbar-x0.025.png.dat" index 3 using 1:($2-$3):($2+$3) with filledcurves lc rgb "#CC79A7" fs transparent solid 0.18 noborder notitle, \
     '' index 3 using 1:2 with lines lw 2 lc rgb "#CC79A7" title "cosil target_divergence=0.5 (2 seeds)", \
     "results-block-picking-dbar-x0.025.png.dat" index 4 using 1:($2-$3):($2+$3) with filledcurves lc rgb "#E69F00" fs transparent solid 0.18 noborder notitle, \
     '' index 4 using 1:2 with lines lw 2 lc rgb "#E69F00" title "cosil target_divergence=1 (2 seeds)", \
     1 with lines dt 2 lw 1.5 lc rgb "black" title "state expert", \
     0 with lines dt 3 lw 1.5 lc rgb "gray40" title "uniform random"
set title "block-picking"
set xlabel "environment steps"
set ylabel "divergence D (COSIL)"
set key below left horizontal maxcols 2
set autoscale y
unset logscale y
plot "results-block-picking-dbar-x0.025.png.dat" index 5 using 1:($2-$3):($2+$3) with filledcurves lc rgb "#0072B2" fs transparent solid 0.18 noborder notitle, \
     '' index 5 using 1:2 with lines lw 2 lc rgb "#0072B2" title "cosil target_divergence=0.1 (2 seeds)", \
     "results-block-picking-dbar-x0.025.png.dat" index 6 using 1:($2-$3):($2+$3) with filledcurves lc rgb "#D55E00" fs transparent solid 0.18 noborder notitle, \
     '' index 6 using 1:2 with lines lw 2 lc rgb "#D55E00" title "cosil target_divergence=0.2 (2 seeds)", \
     "results-block-picking-dbar-x0.025.png.dat" index 7 using 1:($2-$3):($2+$3) with filledcurves lc rgb "#009E73" fs transparent solid 0.18 noborder notitle, \
     '' index 7 using 1:2 with lines lw 2 lc rgb "#009E73" title "cosil target_divergence=0.3 (2 seeds)", \
     "results-block-picking-dbar-x0.025.png.dat" index 8 using 1:($2-$3):($2+$3) with filledcurves lc rgb "#CC79A7" fs transparent solid 0.18 noborder notitle, \
     '' index 8 using 1:2 with lines lw 2 lc rgb "#CC79A7" title "cosil target_divergence=0.5 (2 seeds)", \
     "results-block-picking-dbar-x0.025.png.dat" index 9 using 1:($2-$3):($2+$3) with filledcurves lc rgb "#E69F00" fs transparent solid 0.18 noborder notitle, \
     '' index 9 using 1:2 with lines lw 2 lc rgb "#E69F00" title "cosil target_divergence=1 (2 seeds)"
set title "block-picking"
set xlabel "environment steps"
set ylabel "alpha"
set key below left horizontal maxcols 2
set autoscale y
unset logscale y
plot "results-block-picking-dbar-x0.025.png.dat" index 10 using 1:($2-$3):($2+$3) with filledcurves lc rgb "#0072B2" fs transparent solid 0.18 noborder notitle, \
     '' index 10 using 1:2 with lines lw 2 lc rgb "#0072B2" title "cosil target_divergence=0.1 (2 seeds)", \
     "results-block-picking-dbar-x0.025.png.dat" index 11 using 1:($2-$3):($2+$3) with filledcurves lc rgb "#D55E00" fs transparent solid 0.18 noborder notitle, \
     '' index 11 using 1:2 with lines lw 2 lc rgb "#D55E00" title "cosil target_divergence=0.2 (2 seeds)", \
     "results-block-picking-dbar-x0.025.png.dat" index 12 using 1:($2-$3):($2+$3) with filledcurves lc rgb "#009E73" fs transparent solid 0.18 noborder notitle, \
     '' index 12 using 1:2 with lines lw 2 lc rgb "#009E73" title "cosil target_divergence=0.3 (2 seeds)", \
     "results-block-picking-dbar-x0.025.png.dat" index 13 using 1:($2-$3):($2+$3) with filledcurves lc rgb "#CC79A7" fs transparent solid 0.18 noborder notitle, \
     '' index 13 using 1:2 with lines lw 2 lc rgb "#CC79A7" title "cosil target_divergence=0.5 (2 seeds)", \
     "results-block-picking-dbar-x0.025.png.dat" index 14 using 1:($2-$3):($2+$3) with filledcurves lc rgb "#E69F00" fs transparent solid 0.18 noborder notitle, \
     '' index 14 using 1:2 with lines lw 2 lc rgb "#E69F00" title "cosil target_divergence=1 (2 seeds)"
unset multiplot
